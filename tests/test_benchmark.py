"""The bench times a trainer through the plan it offers (``Trainer.bench``), and never imports or
patches a plugin: its settings run through the harness, its phases are timed by its own timer."""

from __future__ import annotations

import dataclasses
from contextlib import contextmanager

import pytest
from stable_baselines3 import PPO

from optimizers import registry
from optimizers.common import TRAINING_PHASE, UPDATE_PHASE, BenchPlan, BenchRatio, BenchSetting, config_from_dict
from optimizers.common.running import benchmark
from optimizers.common.running import runner as harness


def test_every_trainer_that_offers_a_plan_names_settings_of_its_own_config():
    plans = benchmark.trainer_plans()
    assert "ppo" in plans
    for name, (cls, plan) in plans.items():
        assert isinstance(plan, BenchPlan) and plan.settings[plan.reference].available
        for setting in plan.settings.values():
            config_from_dict(cls.Config, dict(setting.options))  # every option is one of the trainer's
        assert all(len(setting) <= 38 for setting in plan.settings)  # the table's column
    assert not {"ga", "cma"} & set(plans)  # the hook is a trainer's: ask/tell optimisers have none


def test_a_plan_refuses_ratios_of_settings_it_does_not_have():
    with pytest.raises(ValueError, match="unknown"):
        BenchPlan("x", {"a": BenchSetting({})}, timed_phases=lambda timer: None, reference="a", reference_label="A",
                  ratios=(BenchRatio("a / b", "a", "b"),))


def test_a_plans_notes_are_printed_below_its_section_from_the_measured_rates(capsys):
    """``notes`` sees the rates of the settings in the table and its lines end the section (SAC's
    arithmetic floor is printed this way, beside SB3's measured rate)."""
    seen = []

    def notes(rates):
        seen.append(dict(rates))
        return [f"a over raw: {rates['a'][2] / 4:.2f}"]

    plan = BenchPlan("x", {"a": BenchSetting({})}, timed_phases=lambda timer: None, reference="a",
                     reference_label="A", notes=notes)
    benchmark.print_trainer(plan, {"a": (1.0, 2.0, 3.0)}, raw2=10.0, workers=2)
    assert seen == [{"a": (1.0, 2.0, 3.0)}]
    assert capsys.readouterr().out.rstrip().splitlines()[-1] == "a over raw: 0.75"


def test_a_timed_run_reads_the_trainers_own_phases_and_leaves_nothing_patched(tmp_path):
    """PPO's smoke options on a short budget, every environment in a worker: the rates come from
    the phases PPO's timer reported (one training phase, one update a rollout), and SB3's methods
    and the harness's layout are their own again afterwards."""
    _, plan = benchmark.trainer_plans()["ppo"]
    reported: list[tuple[str, float]] = []

    @contextmanager
    def recorded(timer):
        with plan.timed_phases(lambda phase, seconds: (reported.append((phase, seconds)), timer(phase, seconds))):
            yield

    setting = BenchSetting({**registry.get("ppo").SMOKE_OPTIONS, "n_evaluations": 1}, every_env_in_a_worker=True)
    tiny = dataclasses.replace(plan, settings={"tiny": setting}, reference="tiny", ratios=(), timed_phases=recorded)
    learn, train, layout = PPO.learn, PPO.train, harness.vec_env_layout
    whole, training, steady = benchmark.timed_run("ppo", tiny, "tiny", tmp_path / "run", budget_seconds=24.0)
    assert (PPO.learn, PPO.train, harness.vec_env_layout) == (learn, train, layout)
    phases = [phase for phase, _ in reported]
    assert phases.count(TRAINING_PHASE) == 1 and phases.count(UPDATE_PHASE) >= 2
    assert set(phases) == {TRAINING_PHASE, UPDATE_PHASE}
    assert whole > 0 and 0 < training <= steady  # steady: the first update's excess left out


def test_the_cross_engine_section_times_each_half_of_the_same_trials():
    """Issue 51's section: the cross-engine batch, its two halves on the same pool and the MuJoCo
    half on a MuJoCo-only pool, each a rate of the trials it ran (short trials; the rates' sizes
    are for `make bench`, not for a test)."""
    pytest.importorskip("mujoco")
    from optimizers.common import Problem
    from optimizers.common.running.benchmark import cross_engine_rates

    problem = Problem.preset("cross-engine", episode_seconds=1.0, env_kwargs={"start_time": 0.2})
    x = cross_engine_rates(controllers=2, workers=1, repeats=1, problem=problem)
    assert x["trials"] == 2 * problem.scenarios  # each controller in each world of each engine
    for name in ("mixed batch", "PyBullet half", "MuJoCo half", "MuJoCo half, MuJoCo-only pool"):
        share = 1.0 if name == "mixed batch" else 0.5
        assert x[name] == pytest.approx(x["trials"] * share * problem.episode_seconds / x[f"{name} s"])
        assert x[name] > 0
