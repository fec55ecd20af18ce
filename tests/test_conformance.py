"""Every registered optimiser, a later one included, is held to one contract (nevergrad style):
on a tiny budget it stops within the budget, one seed gives identical results, and its best
controller replays to the fitness it reported, through the CLI in a fresh process, as a user
would replay it.

Collection never imports a plugin: one broken plugin fails its own tests and no other's."""

import json
import pickle
import subprocess
import sys

import numpy as np
import pytest

from optimizers import AskTellOptimizer, Budget, Trainer, registry, run
from optimizers.common import config_from_dict, final_evaluation, load_curve
from optimizers.common.trials.evaluation import SerialEvaluator
from optimizers.common.running.runner import HarnessTrainingContext

BUDGET = Budget(60.0)  # simulated seconds: 30 trials of 2 s
CONFORMANCE_BUDGET = Budget(30.0)
"""The conformance run's budget, 15 trials of 2 s: a generation or more of every built-in
optimiser at its SMOKE_OPTIONS (the GA's 4, CMA-ES's 6, random search's batch; PPO's
rollout of 64 steps and SAC's 120 random steps, each with its two evaluations). Nothing it
asserts depends on the size."""
RESUME_BUDGET = Budget(40.0)
"""The checkpoint-resume run's budget: past the third checkpoint of every built-in trainer at
its SMOKE_OPTIONS (SAC saves every 10 s, so at 30 s; PPO before every rollout, about every
second), with an evaluation still to come after it (each trainer's second, at 40 s)."""
NAMES = registry.available()  # names only: nothing is imported at collection


def _without_wall(curve):
    return [{k: v for k, v in line.items() if k != "wall_seconds"} for line in curve]


def _shaped(name, shape):
    cls = registry.get(name)  # a broken plugin fails here, in its own test
    if not issubclass(cls, shape):
        pytest.skip(f"{name} is not a{'n ask/tell optimiser' if shape is AskTellOptimizer else ' trainer'}")
    return cls


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_optimizer_conforms(name, tmp_path, tiny_problem):
    cls = registry.get(name)
    options = dict(cls.SMOKE_OPTIONS)
    a = run(name, tiny_problem, CONFORMANCE_BUDGET, seed=7, run_dir=tmp_path / "a", options=options,
            evaluator="serial")
    b = run(name, tiny_problem, CONFORMANCE_BUDGET, seed=7, run_dir=tmp_path / "b", options=options,
            evaluator="serial")
    assert a.status == "done"
    assert 0 < a.sim_seconds_used <= CONFORMANCE_BUDGET.sim_seconds
    assert a.generations >= 1 and len(load_curve(tmp_path / "a")) == a.generations
    assert _without_wall(load_curve(tmp_path / "a")) == _without_wall(load_curve(tmp_path / "b"))
    assert a.best == b.best
    # the replay's trial is the protocol's first; its robustness suite (held to account in
    # test_robustness) is asserted nothing here, so one episode a condition
    final = final_evaluation(tmp_path / "a", tiny_problem, suite_episodes=1)
    assert final["fitness"] == pytest.approx(a.best_fitness, abs=0, rel=0)
    best = json.loads((tmp_path / "a" / "best.json").read_text())
    assert best["optimizer"] == {"name": name, "entry_point": registry.source(name)}
    # a fresh process, as a user's shell: it finds the controller's kind through the plugin best.json names
    out = subprocess.run([sys.executable, "-m", "optimizers.common.cli", "replay", str(tmp_path / "a" / "best.json"),
                          "--strip", str(tmp_path / "strip.png"), "--strip-frames", "2"],
                         capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert f"distance {a.best['distance']:.3f} m" in out.stdout


@pytest.mark.parametrize("name", NAMES)
def test_ask_tell_optimizer_continues_identically_after_a_pickle(name, tiny_problem):
    """Its pickle is its checkpoint: stopping after any tell and going on from the pickle
    gives the very controllers and fitness of never having stopped."""
    cls = _shaped(name, AskTellOptimizer)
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
        whole = generations(cls(config, tiny_problem, 11, budget=BUDGET), 3, ev)
        first = cls(config, tiny_problem, 11, budget=BUDGET)
        cut = generations(first, 1, ev)
        np.random.seed(12345)  # a global generator disturbed in between must not matter
        cut += generations(pickle.loads(pickle.dumps(first)), 2, ev)
    assert cut == whole


class _Interrupted(BaseException):
    """Stands for a kill: raised right after a checkpoint is written."""


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_trainer_resumes_identically_from_a_checkpoint(name, tmp_path, tiny_problem, monkeypatch):
    """Stopped right after its third checkpoint and run again, a trainer ends with the curve
    and the best of a run that never stopped (a trainer that saves none simply starts over)."""
    cls = _shaped(name, Trainer)
    options = dict(cls.SMOKE_OPTIONS)
    whole = run(name, tiny_problem, RESUME_BUDGET, seed=3, run_dir=tmp_path / "whole", options=options)
    save = HarnessTrainingContext.save_checkpoint
    saves = []

    def save_then_stop(ctx, state):
        save(ctx, state)
        saves.append(ctx.sim_seconds_used)
        if len(saves) == 3:
            raise _Interrupted

    monkeypatch.setattr(HarnessTrainingContext, "save_checkpoint", save_then_stop)
    with pytest.raises(_Interrupted):
        run(name, tiny_problem, RESUME_BUDGET, seed=3, run_dir=tmp_path / "cut", options=options)
    monkeypatch.setattr(HarnessTrainingContext, "save_checkpoint", save)
    np.random.seed(12345)  # a global generator disturbed in between must not matter
    resumed = run(name, tiny_problem, RESUME_BUDGET, seed=3, run_dir=tmp_path / "cut", options=options)
    assert _without_wall(load_curve(tmp_path / "cut")) == _without_wall(load_curve(tmp_path / "whole"))
    assert resumed.best == whole.best and resumed.sim_seconds_used == whole.sim_seconds_used
