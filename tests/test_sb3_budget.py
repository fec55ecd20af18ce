"""An SB3 model trained within the budget (:mod:`optimizers.common.contract.sb3_budget`), which PPO
and SAC train with, used here by a trainer of a third SB3 algorithm (A2C), as an outside RL
plugin would use it: it stops within the budget, evaluates at each interval and once at the
end, and checkpoints on its schedule."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from stable_baselines3 import A2C

from optimizers import Budget, Controller, OptimizerConfig, RunFailed, Trainer, registry, run
from optimizers.common import (BudgetCallback, check_one_step_fits, load_curve, timesteps_left,
                               vector_step_seconds)


@dataclass
class A2CConfig(OptimizerConfig):
    checkpoint_interval: float | None = 5.0
    """Simulated s between checkpoints (None: every rollout)."""


class _Policy(Controller):
    def __init__(self, model: A2C) -> None:
        self.model = model

    def act(self, observation: np.ndarray, time: float) -> np.ndarray:
        return self.model.predict(np.asarray(observation, dtype=np.float32), deterministic=True)[0]


class A2CTrainer(Trainer):
    description = "A2C on the shared SB3 budget callback (test)."
    Config = A2CConfig
    saved_at: list[float] = []

    def train(self, ctx) -> None:
        step_cost = vector_step_seconds(ctx, 1)
        check_one_step_fits(ctx, step_cost)
        vec = ctx.make_vec_env(1)
        try:
            model = A2C("MlpPolicy", vec, n_steps=30, seed=int(self.seed), device="cpu", policy_kwargs={"net_arch": [8]})

            def evaluate(model: A2C) -> None:
                ctx.log(ctx.evaluate(_Policy(model)), timesteps=float(model.num_timesteps))

            def state(callback: BudgetCallback) -> dict[str, float]:
                A2CTrainer.saved_at.append(ctx.sim_seconds_used)
                return {"timesteps": float(callback.model.num_timesteps)}

            callback = BudgetCallback(ctx, step_cost, ctx.budget.sim_seconds / 2, timesteps_left(ctx),
                                      evaluate=evaluate, state=state,
                                      checkpoint_interval=self.config.checkpoint_interval)
            callback.learn(model, resumed=False)
        finally:
            vec.close()


def _run(tmp_path, tiny_problem, budget: float, **options):
    A2CTrainer.saved_at = []
    with registry.registered("a2c_test", A2CTrainer):
        return run("a2c_test", tiny_problem, Budget(budget), seed=0, run_dir=tmp_path, options=options,
                   evaluator="serial")


def test_training_stops_within_the_budget_evaluating_at_each_interval_and_at_the_end(tmp_path, tiny_problem):
    result = _run(tmp_path / "a", tiny_problem, 40.0)
    assert result.status == "done", result.error
    curve = load_curve(tmp_path / "a")
    # a trial is 2 s: the last step is one whose evaluation still fits
    assert 40.0 - 2.0 - 0.5 < result.sim_seconds_used <= 40.0
    assert len(curve) == 2 and curve[0]["sim_seconds"] >= 20.0  # the evaluation at 20 s, and the final policy's
    saved = A2CTrainer.saved_at
    periods = [int((seconds + 1e-9) // 5.0) for seconds in saved]  # a save at most once in each 5 s of the budget
    assert saved[0] == 0.0 and periods == sorted(set(periods)) and len(saved) >= 5
    _run(tmp_path / "b", tiny_problem, 40.0, checkpoint_interval=None)
    assert len(A2CTrainer.saved_at) > len(saved)  # every rollout: every 30 steps, 0.5 simulated s


@pytest.mark.parametrize("budget, options, message", [
    (2.0, {}, "budget 2 sim s leaves no room for one step and the evaluation of its policy (2.01667 sim s)"),
    (40.0, {"checkpoint_interval": 0.0}, "checkpoint_interval must be None (every rollout) or > 0 simulated s; got 0.0"),
])
def test_a_budget_too_small_or_a_checkpoint_interval_of_0_is_refused_in_one_line(tmp_path, tiny_problem, budget,
                                                                                  options, message):
    with pytest.raises(RunFailed) as failed:
        _run(tmp_path, tiny_problem, budget, **options)
    assert failed.value.result.status == "failed" and message in failed.value.result.error
