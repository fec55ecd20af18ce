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

from .api import BudgetSpent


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
    """Keeps the :class:`EpisodeJournal` of the episode under way (outermost wrapper, so the
    replay also runs the inner wrappers' counters, such as the time limit)."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self._journal = EpisodeJournal()

    def reset(self, **kwargs: Any):
        rng_state = copy.deepcopy(self.env.unwrapped.np_random.bit_generator.state)
        self._journal = EpisodeJournal(rng_state, dict(kwargs))
        return self.env.reset(**kwargs)

    def step(self, action):
        self._journal.actions.append(np.array(action, copy=True))
        return self.env.step(action)

    def journal(self) -> EpisodeJournal:
        return self._journal

    def restore(self, journal: EpisodeJournal) -> None:
        """Replay ``journal`` (of an environment of the same problem) into this one."""
        unwrapped = self.env.unwrapped
        if journal.rng_state is not None:
            generator = np.random.Generator(type(unwrapped.np_random.bit_generator)())
            generator.bit_generator.state = copy.deepcopy(journal.rng_state)
            unwrapped.np_random = generator
        self.reset(**journal.reset_kwargs)
        for action in journal.actions:
            self.step(action)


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

    def restore_episodes(self, journals: list[EpisodeJournal]) -> None:
        if len(journals) != self.num_envs:
            raise ValueError(f"{len(journals)} episode journals for {self.num_envs} environments")
        for i, journal in enumerate(journals):
            self.venv.env_method("restore", journal, indices=[i])
