"""Charging a stable-baselines3 vector environment's steps to the run's budget (imported lazily:
it needs SB3, and so torch)."""

from __future__ import annotations

from typing import Any

from stable_baselines3.common.vec_env import VecEnvWrapper


class ChargedVecEnv(VecEnvWrapper):
    """Every ``step`` of the wrapped VecEnv charges ``num_envs x step_seconds`` simulated seconds.

    The charge is made here, in the harness's code, where the simulation is stepped; a
    trainer cannot report its own cost."""

    def __init__(self, venv: Any, meter: Any, step_seconds: float) -> None:
        super().__init__(venv)
        self.meter, self.step_seconds = meter, step_seconds

    def reset(self):
        return self.venv.reset()

    def step_wait(self):
        out = self.venv.step_wait()
        self.meter.charge(self.num_envs * self.step_seconds)
        return out
