"""What every optimiser in a comparison shares: the problem, the budget, and one trial's result."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym

FITNESSES = ("distance", "efficiency")
"""The paper's two fitness functions (§2.4): distance moved, and distance / (energy + k).
Higher is better for both."""


MAX_EPISODE_SECONDS = 600.0
"""s, the longest accepted trial: 30x the paper's 20 s (§2.3); an open-loop controller's whole
action sequence is held in memory (600 s is 36,000 steps x 20 motors)."""

TRUSTED_ENV_IDS = ("humanoid_crawl_env:HumanoidCrawl-v0", "HumanoidCrawl-v0")
"""Env ids a file (best.json, run.json) may name without a flag: an id of the form
``module:Name`` makes Gymnasium import ``module``, so a file naming any other could make the
tool import any module."""


def check_env_id(env_id: Any, what: str, allowed: tuple[str, ...] = ()) -> None:
    """Refuse an env id from a file unless it is this package's or one the user allowed."""
    if env_id not in TRUSTED_ENV_IDS and env_id not in allowed:
        raise ValueError(f"{what} names env id {env_id!r}, which is not this package's "
                         f"({', '.join(TRUSTED_ENV_IDS)}); it is not imported. Pass --allow-env-id {env_id} "
                         f"if you trust it")


@dataclass(frozen=True)
class Problem:
    """What every optimiser in a comparison is judged on: one environment, one trial length, one fitness."""

    env_id: str = "humanoid_crawl_env:HumanoidCrawl-v0"
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    """Keywords for the environment (friction, joint_strength, ...)."""
    episode_seconds: float = 20.0
    """Simulated seconds of one trial (§2.3: 20 s)."""
    fitness: str = "efficiency"
    """``"distance"`` (Fig. 4) or ``"efficiency"`` = distance / (energy + k) (Fig. 7); higher is better."""

    def __post_init__(self) -> None:
        if self.fitness not in FITNESSES:
            raise ValueError(f"fitness must be one of {FITNESSES}; got {self.fitness!r}")
        if isinstance(self.episode_seconds, bool) or not isinstance(self.episode_seconds, (int, float)) \
                or not (math.isfinite(self.episode_seconds) and self.episode_seconds > 0):
            raise ValueError(f"episode_seconds must be > 0; got {self.episode_seconds!r}")
        object.__setattr__(self, "env_kwargs", dict(self.env_kwargs))
        if self.episode_seconds > MAX_EPISODE_SECONDS:
            raise ValueError(f"episode_seconds must be <= {MAX_EPISODE_SECONDS:g} s; got {self.episode_seconds!r}")
        steps = self.episode_seconds * self.control_hz
        if abs(steps - round(steps)) > 1e-9:
            raise ValueError(f"episode_seconds must be a whole number of control steps (1/{self.control_hz} s); "
                             f"got {self.episode_seconds!r}")
        start = self.env_kwargs.get("start_time", 2.0)
        if isinstance(start, (int, float)) and not isinstance(start, bool) and self.episode_seconds <= start:
            raise ValueError(f"episode_seconds must be longer than the env's start_time ({start:g} s, when the "
                             f"start point is taken, §2.4): a shorter trial scores every controller 0; got "
                             f"{self.episode_seconds!r}")

    def check(self) -> None:
        """Build the environment once, so a bad keyword is one clear error before any run starts."""
        try:
            self.make_env().close()
        except TypeError as e:
            raise ValueError(f"bad environment keywords {dict(self.env_kwargs)}: {e}") from None

    @property
    def control_hz(self) -> int:
        return int(self.env_kwargs.get("control_hz", 60))

    @property
    def episode_steps(self) -> int:
        """Control steps of one trial; ``episode_seconds`` is a whole number of them."""
        return int(round(self.episode_seconds * self.control_hz))

    def make_env(self, **overrides: Any) -> gym.Env:
        """The problem's environment, truncated after one trial."""
        return gym.make(self.env_id, max_episode_steps=self.episode_steps, **{**self.env_kwargs, **overrides})

    def with_env_kwargs(self, **kwargs: Any) -> Problem:
        """This problem with some environment keywords changed (e.g. ``reset_noise_scale``)."""
        return dataclasses.replace(self, env_kwargs={**self.env_kwargs, **kwargs})

    def to_dict(self) -> dict[str, Any]:
        return {"env_id": self.env_id, "env_kwargs": dict(self.env_kwargs),
                "episode_seconds": self.episode_seconds, "fitness": self.fitness}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Problem:
        return cls(**{k: d[k] for k in ("env_id", "env_kwargs", "episode_seconds", "fitness") if k in d})


BUDGET_PRESETS: dict[str, float] = {
    "smoke": 120.0,
    "quick": 30_000.0,
    "paper": 200_000.0,
}
"""Simulated seconds. ``smoke``: a few seconds of wall time, to check that a method runs end to
end (the harness applies each optimiser's ``SMOKE_OPTIONS`` for it). ``quick``: about 10
minutes of a GA run on 2 cores. ``paper``: 100 generations x 100 trials x 20 s (§2.3)."""


@dataclass(frozen=True)
class Budget:
    """Simulated seconds of physics an optimiser may spend; charged where the simulation runs.

    ``preset`` is the name it was given by (``smoke``, ``quick``, ``paper``), or None."""

    sim_seconds: float
    preset: str | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if isinstance(self.sim_seconds, bool) or not isinstance(self.sim_seconds, (int, float)) \
                or not (math.isfinite(self.sim_seconds) and self.sim_seconds > 0):
            raise ValueError(f"budget must be a positive number of simulated seconds; got {self.sim_seconds!r}")

    @property
    def smoke(self) -> bool:
        """Whether this is the ``smoke`` preset, for which optimisers run their ``SMOKE_OPTIONS``."""
        return self.preset == "smoke"

    @classmethod
    def parse(cls, value: str | float) -> Budget:
        """A preset name (smoke, quick, paper) or a number of simulated seconds."""
        if isinstance(value, str) and value in BUDGET_PRESETS:
            return cls(BUDGET_PRESETS[value], value)
        try:
            return cls(float(value))
        except (TypeError, ValueError) as e:
            if "budget must" in str(e):
                raise
            raise ValueError(f"budget must be one of {sorted(BUDGET_PRESETS)} or a number of "
                             f"simulated seconds; got {value!r}") from None


@dataclass(frozen=True)
class EpisodeResult:
    """The paper's measures of one trial, and what it cost. ``fitness`` is 0 if ``terminated``."""

    fitness: float
    distance: float
    energy: float
    efficiency: float
    sim_seconds: float
    terminated: bool = False

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)
