"""A trainer's environments: every step charged to the run's budget, and each environment's
state savable mid-episode, so that a trainer run resumes exactly (imported lazily: it needs
SB3, and so torch)."""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper

from .plugin import BudgetSpent


@dataclass
class EpisodeJournal:
    """Enough to bring an environment back to where it is: its generator's state before the
    episode's reset, that reset's arguments, and every action since.

    PyBullet cannot save a world bit-identically (``restoreState`` keeps contact caches), but
    the environment is deterministic, so replaying the episode from its reset rebuilds the
    state exactly."""

    rng_state: dict[str, Any] | None = None
    reset_kwargs: dict[str, Any] = field(default_factory=dict)
    actions: list[np.ndarray] = field(default_factory=list)


class JournaledEnv(gym.Wrapper):
    """Keeps the :class:`EpisodeJournal` of the episode under way. It must be the outermost
    wrapper, so that every reset (SB3's workers reset an env on done) goes through it, and a
    replay runs the inner wrappers' counters too, such as the time limit."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self._journal = EpisodeJournal()

    def reset(self, **kwargs: Any):
        self._journal = EpisodeJournal(self.env.unwrapped.np_random.bit_generator.state, dict(kwargs))
        return self.env.reset(**kwargs)

    def step(self, action):
        self._journal.actions.append(np.array(action, copy=True))
        return self.env.step(action)

    def journal(self) -> EpisodeJournal:
        return copy.deepcopy(self._journal)  # a snapshot: the live one grows with every step

    def restore(self, journal: EpisodeJournal) -> np.ndarray:
        """Replay ``journal`` (of an environment of the same problem) into this one; return
        the observation it ends on."""
        if journal.rng_state is None:
            raise ValueError("this episode journal is of an environment that was never reset")
        self.env.unwrapped.np_random.bit_generator.state = journal.rng_state
        observation, _ = self.reset(**journal.reset_kwargs)
        for action in journal.actions:
            observation = self.step(action)[0]
        return observation


class ChargedVecEnv(VecEnvWrapper):
    """Every ``step`` of the wrapped VecEnv (of :class:`JournaledEnv` environments) charges
    ``num_envs x step_seconds`` simulated seconds, and a step the budget cannot pay for is
    refused with :class:`BudgetSpent`.

    The charge is made here, in the harness's code, where the simulation is stepped; a
    trainer cannot report its own cost, nor overspend. :meth:`episode_journals` and
    :meth:`restore_episodes` save and restore the environments' states (for checkpoints);
    restoring is not charged, since those steps were charged when first taken."""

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

    def episode_journals(self) -> list[EpisodeJournal]:
        return self.venv.env_method("journal")

    def restore_episodes(self, journals: list[EpisodeJournal]) -> np.ndarray:
        """Replay each environment's journal into it; return the observations they end on."""
        if len(journals) != self.num_envs:
            raise ValueError(f"{len(journals)} episode journals for {self.num_envs} environments")
        return np.stack([self.venv.env_method("restore", journal, indices=[i])[0]
                         for i, journal in enumerate(journals)])
