"""A stable-baselines3 model trained within the harness's budget: the callback that stops its
``learn`` at the last step that fits, evaluates its policy at regular points of the budget (its
curve, on the same axes as every optimiser's) and saves the trainer's checkpoints.

PPO's and SAC's trainers train this way; a trainer of another SB3 algorithm can too. It needs
only the :class:`~optimizers.common.contract.plugin.TrainingContext` (what is charged, the
budget, the problem's evaluation), and the trainer's own ``evaluate`` and checkpoint ``state``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback

from .plugin import TrainingContext

TOLERANCE_SECONDS = 1e-9
"""Simulated s by which a point of the budget (an evaluation, a checkpoint) counts as reached:
the charged seconds are sums of ``1 / control_hz`` steps, whose float rounding would otherwise
put a point due at exactly 10 s one step late."""


def vector_step_seconds(ctx: TrainingContext, n_envs: int) -> float:
    """Simulated s one step of ``n_envs`` charged environments costs, computed as the harness
    charges it (``n_envs`` x one control step)."""
    return n_envs * (1.0 / ctx.problem.control_hz)


def fits_in_budget(ctx: TrainingContext, step_cost: float) -> bool:
    """Whether one more vector step (``step_cost`` simulated s), and then the evaluation of the
    policy training ends with (charged like any evaluation: ``problem.evaluation_seconds``, K
    trials), keep the charged simulated seconds within the budget.

    Exact, with no tolerance: stricter than the harness's own check, so the harness never has
    to refuse a step (``BudgetSpent``), and the run never charges more than its budget."""
    return ctx.sim_seconds_used + step_cost + ctx.problem.evaluation_seconds <= ctx.budget.sim_seconds


def check_one_step_fits(ctx: TrainingContext, step_cost: float) -> None:
    """A ValueError in one line unless the budget pays for one vector step and the evaluation of
    its policy (:func:`fits_in_budget`)."""
    if not fits_in_budget(ctx, step_cost):
        raise ValueError(f"budget {ctx.budget.sim_seconds:g} sim s leaves no room for one step and the "
                         f"evaluation of its policy ({step_cost + ctx.problem.evaluation_seconds:g} sim s)")


def timesteps_left(ctx: TrainingContext) -> int:
    """``learn``'s ``total_timesteps`` for a new model: at least every step the budget has left
    (so ``learn`` never ends early; the callback stops it at the last step that fits)."""
    return math.ceil(ctx.sim_seconds_left * ctx.problem.control_hz)


class BudgetCallback(BaseCallback):
    """Stops training after the last step that fits in the budget (:func:`fits_in_budget`), evaluates the
    policy at every ``interval`` simulated seconds of it, and saves a checkpoint at the start of
    a rollout (so after an update): every rollout when ``checkpoint_interval`` is None (PPO's
    choice: a rollout is thousands of steps), else once every ``checkpoint_interval`` simulated
    seconds, and before the first (SAC's: a rollout is one step, a checkpoint the whole replay
    buffer).

    ``evaluate(model)``: the trainer's evaluation of the model's current policy (charged by the
    harness, which keeps it if best); ``state(callback)``: what the trainer's checkpoint holds,
    given to ``ctx.save_checkpoint``. ``total_timesteps``: ``learn``'s, kept for the checkpoint.
    A resumed run sets :attr:`next_evaluation`, :attr:`next_checkpoint` and
    :attr:`last_evaluated_at` back to the checkpoint's before :meth:`learn`."""

    def __init__(self, ctx: TrainingContext, step_cost: float, interval: float, total_timesteps: int, *,
                 evaluate: Callable[[BaseAlgorithm], Any], state: Callable[[BudgetCallback], Any],
                 checkpoint_interval: float | None = None) -> None:
        super().__init__()
        if checkpoint_interval is not None and not checkpoint_interval > 0:
            raise ValueError(f"checkpoint_interval must be None (every rollout) or > 0 simulated s; "
                             f"got {checkpoint_interval!r}")
        self.ctx, self.step_cost, self.interval, self.total_timesteps = ctx, step_cost, interval, total_timesteps
        self.checkpoint_interval = checkpoint_interval
        self._evaluate, self._state = evaluate, state
        self.next_evaluation = interval
        """Simulated s of the budget at which the policy is evaluated next."""
        self.next_checkpoint = 0.0
        """Simulated s after which the next rollout saves a checkpoint (``checkpoint_interval``)."""
        self.last_evaluated_at: float | None = None
        """The charged simulated s after the last evaluation (None: none yet)."""

    def _on_rollout_start(self) -> None:
        if self.checkpoint_interval is not None:
            used = self.ctx.sim_seconds_used
            if used + TOLERANCE_SECONDS < self.next_checkpoint:
                return
            while self.next_checkpoint <= used + TOLERANCE_SECONDS:
                self.next_checkpoint += self.checkpoint_interval
        self.ctx.save_checkpoint(self._state(self))

    def _on_step(self) -> bool:
        used = self.ctx.sim_seconds_used
        if used + TOLERANCE_SECONDS >= self.next_evaluation:
            self.evaluate()
            while self.next_evaluation <= used + TOLERANCE_SECONDS:
                self.next_evaluation += self.interval
        return fits_in_budget(self.ctx, self.step_cost)  # False ends model.learn before the next step

    def evaluate(self) -> None:
        """Evaluate the model's policy now (the trainer's ``evaluate``)."""
        self._evaluate(self.model)
        self.last_evaluated_at = self.ctx.sim_seconds_used  # after the evaluation's own charge

    def learn(self, model: BaseAlgorithm, resumed: bool) -> None:
        """Train ``model`` to the end of the budget, then evaluate the policy training ended
        with, unless it was just evaluated. ``resumed``: the model and this callback are a
        checkpoint's, so SB3's step count goes on from the model's own."""
        model.learn(total_timesteps=self.total_timesteps - model.num_timesteps, callback=self,
                    reset_num_timesteps=not resumed, progress_bar=False)
        if self.last_evaluated_at != self.ctx.sim_seconds_used:
            self.evaluate()  # the policy training ended with
