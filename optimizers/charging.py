"""Charging a stable-baselines3 vector environment's steps to the run's budget (imported lazily:
it needs SB3, and so torch)."""

from __future__ import annotations

from typing import Any

from stable_baselines3.common.vec_env import VecEnvWrapper

from .api import BudgetSpent


class ChargedVecEnv(VecEnvWrapper):
    """Every ``step`` of the wrapped VecEnv charges ``num_envs x step_seconds`` simulated
    seconds, and a step the budget cannot pay for is refused with :class:`BudgetSpent`.

    The charge is made here, in the harness's code, where the simulation is stepped; a
    trainer cannot report its own cost, nor overspend."""

    def __init__(self, venv: Any, meter: Any, step_seconds: float) -> None:
        super().__init__(venv)
        self.meter, self.cost = meter, venv.num_envs * step_seconds

    def reset(self):
        return self.venv.reset()

    def step_async(self, actions) -> None:
        if not self.meter.fits(self.cost):
            raise BudgetSpent(f"budget spent: {self.meter.used:g} of {self.meter.budget.sim_seconds:g} sim s used, "
                              f"a step costs {self.cost:g}")
        self.venv.step_async(actions)

    def step_wait(self):
        out = self.venv.step_wait()
        self.meter.charge(self.cost)
        return out
