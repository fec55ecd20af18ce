"""Every registered optimiser, a later one included, is held to one contract (nevergrad style):
on a tiny budget it stops within the budget, one seed gives identical results, and its best
controller replays to the fitness it reported."""

import pytest

import custom_optimizer  # noqa: F401  (the example plugin is held to the contract too)
from optimizers import Budget, registry, run
from optimizers.harness import final_evaluation, load_curve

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
    assert 0 < a.sim_seconds_used <= BUDGET.sim_seconds + 1.0 / tiny_problem.control_hz * 8
    assert a.generations >= 1 and len(load_curve(tmp_path / "a")) == a.generations
    assert _without_wall(load_curve(tmp_path / "a")) == _without_wall(load_curve(tmp_path / "b"))
    assert a.best == b.best
    assert final_evaluation(tmp_path / "a", tiny_problem)["fitness"] == pytest.approx(a.best_fitness, abs=0, rel=0)
