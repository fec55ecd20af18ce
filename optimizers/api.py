"""The optimiser plugin API: problems, budgets, controllers, and the two optimiser shapes.

A comparison fixes one :class:`Problem` (environment, episode length, fitness) and one
:class:`Budget` (simulated seconds) for every optimiser. Optimisers come in two shapes:

* :class:`AskTellOptimizer` for black-box search over controllers. The harness owns the
  loop: it asks for a batch, evaluates it where the simulation runs (and charges the
  budget there), and tells the fitnesses back. The whole optimiser pickles, which is its
  checkpoint.
* :class:`Trainer` for methods that drive environments themselves (PPO). They get
  environments from the harness's :class:`TrainingContext`, which charges every
  environment step to the same budget.

Controllers map (observation, time) to an action. :class:`OpenLoopController`\\ s ignore
the observation, and save to and load from JSON (:func:`save_controller`), never pickle.
"""

from __future__ import annotations

import dataclasses
import json
import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

FITNESSES = ("distance", "efficiency")
"""The paper's two fitness functions (§2.4): distance moved, and distance / (energy + k)."""

SCHEMA_VERSION = 1
"""Version of the controller JSON files."""


@dataclass(frozen=True)
class Problem:
    """What every optimiser in a comparison is judged on: one environment, one trial length, one fitness."""

    env_id: str = "humanoid_crawl_env:HumanoidCrawl-v0"
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    """Keywords for the environment (friction, joint_strength, ...)."""
    episode_seconds: float = 20.0
    """Simulated seconds of one trial (§2.3: 20 s)."""
    fitness: str = "efficiency"
    """``"distance"`` (Fig. 4) or ``"efficiency"`` = distance / (energy + k) (Fig. 7)."""

    def __post_init__(self) -> None:
        if self.fitness not in FITNESSES:
            raise ValueError(f"fitness must be one of {FITNESSES}; got {self.fitness!r}")
        if not (math.isfinite(self.episode_seconds) and self.episode_seconds > 0):
            raise ValueError(f"episode_seconds must be > 0; got {self.episode_seconds!r}")
        object.__setattr__(self, "env_kwargs", dict(self.env_kwargs))
        steps = self.episode_seconds * self.control_hz
        if abs(steps - round(steps)) > 1e-9:
            raise ValueError(f"episode_seconds must be a whole number of control steps (1/{self.control_hz} s); "
                             f"got {self.episode_seconds!r}")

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
"""Simulated seconds. ``smoke``: a few seconds of wall time, for tests. ``quick``: about
10 minutes on 2 cores (the env runs ~27x real time per core). ``paper``: 100 generations
x 100 trials x 20 s (§2.3)."""


@dataclass(frozen=True)
class Budget:
    """Simulated seconds of physics an optimiser may spend; charged where the simulation runs."""

    sim_seconds: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.sim_seconds) and self.sim_seconds > 0):
            raise ValueError(f"budget must be a positive number of simulated seconds; got {self.sim_seconds!r}")

    @classmethod
    def parse(cls, value: str | float) -> Budget:
        """A preset name (smoke, quick, paper) or a number of simulated seconds."""
        if isinstance(value, str) and value in BUDGET_PRESETS:
            return cls(BUDGET_PRESETS[value])
        try:
            return cls(float(value))
        except ValueError as e:
            if "budget must" in str(e):
                raise
            raise ValueError(f"budget must be one of {sorted(BUDGET_PRESETS)} or a number of "
                             f"simulated seconds; got {value!r}") from None


# -- controllers ------------------------------------------------------------------------------

class Controller(ABC):
    """Maps (observation, time in s since reset) to an action in [-1, 1]^20."""

    @abstractmethod
    def act(self, observation: np.ndarray, time: float) -> np.ndarray: ...


CONTROLLER_KINDS: dict[str, type[OpenLoopController]] = {}


class OpenLoopController(Controller):
    """A controller that ignores the observation: a function of time only (§2.2).

    Subclasses set ``kind`` (its name in JSON files), implement :meth:`actions`,
    :meth:`to_dict` and :meth:`from_dict`, and are registered by ``kind`` on definition.
    """

    kind: ClassVar[str]

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "kind" in cls.__dict__:
            other = CONTROLLER_KINDS.get(cls.kind)
            if other is not None and other.__qualname__ != cls.__qualname__:
                raise ValueError(f"controller kind {cls.kind!r} is taken by {other.__module__}.{other.__qualname__}")
            CONTROLLER_KINDS[cls.kind] = cls

    @abstractmethod
    def actions(self, times: np.ndarray) -> np.ndarray:
        """(len(times), 20) actions at the given times (s); values outside [-1, 1] are clipped by the env."""

    def act(self, observation: np.ndarray, time: float) -> np.ndarray:
        return self.actions(np.array([time]))[0]

    @abstractmethod
    def to_dict(self) -> dict[str, Any]: ...

    @classmethod
    @abstractmethod
    def from_dict(cls, d: Mapping[str, Any]) -> OpenLoopController: ...


def controller_document(controller: OpenLoopController, problem: Problem,
                        extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The JSON document of a controller: schema version, kind, the controller, the problem it was made for."""
    return {"schema_version": SCHEMA_VERSION, "kind": controller.kind,
            "controller": controller.to_dict(), "problem": problem.to_dict(), **(extra or {})}


def save_controller(path: str | Path, controller: OpenLoopController, problem: Problem,
                    extra: Mapping[str, Any] | None = None) -> None:
    """Write ``controller`` to ``path`` as JSON (atomically); :func:`load_controller` reads it back."""
    from .results import write_json

    write_json(Path(path), controller_document(controller, problem, extra))


def load_controller(path: str | Path) -> tuple[Controller, Problem]:
    """Read a controller file written by :func:`save_controller` (or a trainer's manifest)."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError:
        raise ValueError(f"controller file not found: {path}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ValueError(f"controller file {path} is not valid JSON: {e}") from None
    if not isinstance(doc, dict) or doc.get("schema_version") != SCHEMA_VERSION:
        raise ValueError(f"{path}: not a controller file of schema version {SCHEMA_VERSION}")
    kind = doc.get("kind")
    if kind not in CONTROLLER_KINDS and kind not in CONTROLLER_LOADERS:
        _import_builtin_kinds()  # their modules register their kinds on import
    try:
        problem = Problem.from_dict(doc["problem"])
    except (KeyError, TypeError, ValueError) as e:
        raise ValueError(f"{path}: missing or corrupt problem: {e}") from None
    if kind in CONTROLLER_LOADERS:
        return CONTROLLER_LOADERS[kind](path, doc), problem
    if kind not in CONTROLLER_KINDS:
        raise ValueError(f"{path}: unknown controller kind {kind!r}; known: {sorted(CONTROLLER_KINDS)}")
    try:
        controller = CONTROLLER_KINDS[kind].from_dict(doc["controller"])
    except (KeyError, TypeError, ValueError) as e:
        raise ValueError(f"{path}: corrupt {kind} controller: {e}") from None
    return controller, problem


CONTROLLER_LOADERS: dict[str, Callable[[Path, dict], Controller]] = {}
"""Loaders for controllers that are not plain JSON (a trainer's policy files), by kind."""


def _import_builtin_kinds() -> None:
    """Import the built-in optimiser modules so their controller kinds are registered."""
    from . import registry

    registry.import_builtins()


# -- one trial --------------------------------------------------------------------------------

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


def rollout(env: gym.Env, controller: Controller, problem: Problem, seed: int = 0) -> EpisodeResult:
    """Run one trial of ``problem`` with ``controller`` on ``env`` (made by ``problem.make_env``).

    Steps the unwrapped env: the trial length is counted here, and the wrappers' checks
    would only cost time. An open-loop controller's whole action sequence is computed at once
    and played with ``env.play``, which skips the observations it would not read.
    """
    base = env.unwrapped
    obs, info = base.reset(seed=seed)
    steps, hz = problem.episode_steps, problem.control_hz
    times = np.arange(steps) / hz
    if isinstance(controller, OpenLoopController):
        terminated, info = base.play(controller.actions(times))
    else:
        terminated = False
        for t in times:
            obs, _, terminated, _, info = base.step(controller.act(obs, float(t)))
            if terminated:
                break
    # A trial whose physics blew up is worth nothing, however far its last finite state got:
    # optimisers must not learn to exploit an engine fault (the paper's §3 drop at generation 69).
    fitness = 0.0 if terminated else info[problem.fitness]
    return EpisodeResult(float(fitness), float(info["distance"]), float(info["energy"]),
                         float(info["efficiency"]), float(info["time"]), bool(terminated))


# -- optimisers -------------------------------------------------------------------------------

@dataclass
class OptimizerConfig:
    """Base of every optimiser's config dataclass; each field has a default and a docstring."""


class Optimizer(ABC):
    """What both optimiser shapes share: a name, a one-line description, a config dataclass,
    named presets, and options for a tiny run. Higher fitness is better. All randomness must
    come from generators seeded by ``seed`` (never a global one): one seed, one result."""

    name: ClassVar[str]
    description: ClassVar[str]
    """One line for ``humanoid-crawl list``."""
    Config: ClassVar[type[OptimizerConfig]]
    PRESETS: ClassVar[dict[str, dict[str, Any]]] = {}
    """Named config overrides, chosen as ``name:preset`` (e.g. ``ga:annealed``)."""
    SMOKE_OPTIONS: ClassVar[dict[str, Any]] = {}
    """Config overrides that keep a run tiny (used by the conformance test and smoke budgets)."""

    def __init__(self, config: OptimizerConfig, problem: Problem, seed: int) -> None:
        self.config, self.problem, self.seed = config, problem, seed


class AskTellOptimizer(Optimizer):
    """Black-box search over controllers (evosax/pycma style).

    The harness calls :meth:`ask`, evaluates every controller once, and calls :meth:`tell`
    with the fitnesses in the same order. The object must pickle: its pickle is the run's
    checkpoint, and an unpickled copy must continue exactly as the original would.
    """

    @abstractmethod
    def ask(self) -> list[OpenLoopController]:
        """The next batch of controllers to evaluate (one generation)."""

    @abstractmethod
    def tell(self, controllers: list[OpenLoopController], fitness: list[float]) -> dict[str, float]:
        """Receive the fitness of each controller of the last :meth:`ask`; return extra
        statistics to log on this generation's curve line (e.g. population mean)."""


class BudgetSpent(RuntimeError):
    """Raised by a charged environment asked for a step that the budget cannot pay for."""


class TrainingContext(ABC):
    """What the harness gives a :class:`Trainer`: charged environments, evaluation, logging."""

    problem: Problem
    budget: Budget
    seed: int
    run_dir: Path

    @property
    @abstractmethod
    def sim_seconds_used(self) -> float: ...

    @property
    def sim_seconds_left(self) -> float:
        return self.budget.sim_seconds - self.sim_seconds_used

    @abstractmethod
    def make_vec_env(self, n_envs: int) -> Any:
        """A stable-baselines3 VecEnv of ``n_envs`` environments of the problem (processes
        when more than one), every step of which is charged to the budget; a step that would
        overspend it raises :class:`BudgetSpent`. Its ``episode_journals()`` and
        ``restore_episodes(journals)`` save and restore the environments mid-episode
        (:class:`optimizers.charging.ChargedVecEnv`)."""

    @abstractmethod
    def evaluate(self, controller: Controller) -> EpisodeResult:
        """Evaluate by the harness's protocol; not charged to the budget."""

    @abstractmethod
    def log(self, result: EpisodeResult, **extra: float) -> None:
        """Add a point to the run's curve (fitness of the current policy now)."""

    @abstractmethod
    def save_best(self, kind: str, manifest: Mapping[str, Any], result: EpisodeResult,
                  files: Mapping[str, bytes] | None = None) -> bool:
        """Offer a policy evaluated to ``result``; if it is the best so far (and its trial did
        not blow up), write its ``files`` (name -> bytes) into ``run_dir`` and ``best.json`` =
        ``{schema_version, kind, problem, result, **manifest}``, loaded back by
        ``CONTROLLER_LOADERS[kind]``, and return True. The files go into every later
        checkpoint, so a resumed run's best files always match its ``best.json``."""

    @abstractmethod
    def save_checkpoint(self, state: Any) -> None:
        """Save the trainer's whole state (any picklable object) together with the harness's
        counters, atomically; include ``vec.episode_journals()`` to resume the environments
        mid-episode. A killed run resumes from the last one saved."""

    @abstractmethod
    def load_checkpoint(self) -> Any | None:
        """The state of this run's last ``save_checkpoint``, or None on a fresh start."""


class Trainer(Optimizer):
    """A method that drives environments itself (PPO). Stops when ``ctx.sim_seconds_left`` is spent.

    To resume after a kill, it saves its state with ``ctx.save_checkpoint`` at points it can
    continue from (PPO: after every update), and starts from ``ctx.load_checkpoint()`` when
    that is not None; the harness restores the budget used, the curve and the best. A trainer
    that never saves starts again from the beginning."""

    @abstractmethod
    def train(self, ctx: TrainingContext) -> None: ...


def config_from_dict(config_cls: type[OptimizerConfig], values: Mapping[str, Any] | None) -> OptimizerConfig:
    """Build a config dataclass, with a clear error naming unknown fields and the accepted ones."""
    values = dict(values or {})
    fields = {f.name for f in dataclasses.fields(config_cls)}
    unknown = sorted(set(values) - fields)
    if unknown:
        raise ValueError(f"unknown option(s) {unknown} for {config_cls.__name__}; accepted: {sorted(fields)}")
    types = {f.name: str(f.type) for f in dataclasses.fields(config_cls)}
    for key, value in values.items():
        if not _fits(types[key], value):
            raise ValueError(f"{config_cls.__name__}.{key} must be {types[key]}; got {value!r}")
    return config_cls(**values)


_SIMPLE = {"int": (int,), "float": (int, float), "bool": (bool,), "str": (str,), "None": (type(None),)}


def _fits(annotation: str, value: Any) -> bool:
    """Whether ``value`` fits a simple annotation such as ``int``, ``float | None``; others pass."""
    parts = [a.strip() for a in annotation.split("|")]
    if not all(a in _SIMPLE for a in parts):
        return True
    if isinstance(value, bool) and "bool" not in parts:
        return False
    return any(isinstance(value, _SIMPLE[a]) for a in parts)
