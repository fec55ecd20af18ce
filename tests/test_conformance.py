"""Every registered optimiser, a later one included, is held to one contract (nevergrad style):
on a tiny budget it stops within the budget, one seed gives identical results, and its best
controller replays to the fitness it reported."""

import json
import pickle

import numpy as np
import pytest

import custom_optimizer  # noqa: F401  (the example plugin is held to the contract too)
from optimizers import AskTellOptimizer, Budget, Trainer, registry, run
from optimizers.api import config_from_dict
from optimizers.evaluation import SerialEvaluator
from optimizers.harness import HarnessTrainingContext, final_evaluation, load_curve

BUDGET = Budget(60.0)  # simulated seconds: 30 trials of 2 s


def _without_wall(curve):
    return [{k: v for k, v in line.items() if k != "wall_seconds"} for line in curve]


@pytest.mark.parametrize("name", sorted(set(registry.available()) - {"failing_search"}))
def test_optimizer_conforms(name, tmp_path, tiny_problem):
    cls = registry.get(name)
    options = dict(cls.SMOKE_OPTIONS)
    a = run(name, tiny_problem, BUDGET, seed=7, run_dir=tmp_path / "a", options=options, evaluator="serial")
    b = run(name, tiny_problem, BUDGET, seed=7, run_dir=tmp_path / "b", options=options, evaluator="serial")
    assert a.status == "done"
    assert 0 < a.sim_seconds_used <= BUDGET.sim_seconds
    assert a.generations >= 1 and len(load_curve(tmp_path / "a")) == a.generations
    assert _without_wall(load_curve(tmp_path / "a")) == _without_wall(load_curve(tmp_path / "b"))
    assert a.best == b.best
    assert final_evaluation(tmp_path / "a", tiny_problem)["fitness"] == pytest.approx(a.best_fitness, abs=0, rel=0)


@pytest.mark.parametrize("name", sorted(n for n in set(registry.available()) - {"failing_search"}
                                        if issubclass(registry.get(n), AskTellOptimizer)))
def test_ask_tell_optimizer_continues_identically_after_a_pickle(name, tiny_problem):
    """Its pickle is its checkpoint: stopping after any tell and going on from the pickle
    gives the very controllers and fitness of never having stopped."""
    cls = registry.get(name)
    config = config_from_dict(cls.Config, cls.SMOKE_OPTIONS)

    def generations(optimizer, n, evaluator):
        out = []
        for _ in range(n):
            batch = optimizer.ask()
            fitness = [r.fitness for r in evaluator.evaluate(batch)]
            optimizer.tell(batch, fitness)
            out.append(([json.dumps(c.to_dict()) for c in batch], fitness))
        return out

    with SerialEvaluator(tiny_problem) as ev:
        whole = generations(cls(config, tiny_problem, 11), 3, ev)
        first = cls(config, tiny_problem, 11)
        cut = generations(first, 1, ev)
        np.random.seed(12345)  # a global generator disturbed in between must not matter
        cut += generations(pickle.loads(pickle.dumps(first)), 2, ev)
    assert cut == whole


class _Interrupted(BaseException):
    """Stands for a kill: raised right after a checkpoint is written."""


@pytest.mark.parametrize("name", sorted(n for n in set(registry.available()) - {"failing_search"}
                                        if issubclass(registry.get(n), Trainer)))
def test_trainer_resumes_identically_from_a_checkpoint(name, tmp_path, tiny_problem, monkeypatch):
    """Stopped right after its third checkpoint and run again, a trainer ends with the curve
    and the best of a run that never stopped (a trainer that saves none simply starts over)."""
    options = dict(registry.get(name).SMOKE_OPTIONS)
    whole = run(name, tiny_problem, BUDGET, seed=3, run_dir=tmp_path / "whole", options=options)
    save = HarnessTrainingContext.save_checkpoint
    saves = []

    def save_then_stop(ctx, state):
        save(ctx, state)
        saves.append(ctx.sim_seconds_used)
        if len(saves) == 3:
            raise _Interrupted

    monkeypatch.setattr(HarnessTrainingContext, "save_checkpoint", save_then_stop)
    with pytest.raises(_Interrupted):
        run(name, tiny_problem, BUDGET, seed=3, run_dir=tmp_path / "cut", options=options)
    monkeypatch.setattr(HarnessTrainingContext, "save_checkpoint", save)
    np.random.seed(12345)  # a global generator disturbed in between must not matter
    resumed = run(name, tiny_problem, BUDGET, seed=3, run_dir=tmp_path / "cut", options=options)
    assert _without_wall(load_curve(tmp_path / "cut")) == _without_wall(load_curve(tmp_path / "whole"))
    assert resumed.best == whole.best and resumed.sim_seconds_used == whole.sim_seconds_used
