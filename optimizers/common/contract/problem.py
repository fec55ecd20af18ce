"""What every optimiser in a comparison shares: the problem, the budget, and one trial's result."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

FITNESSES = ("distance", "efficiency", "safe_efficiency", "forwards", "backwards", "sideways_left",
             "sideways_right", "turn_left", "turn_right", "course_progress")
"""The paper's two fitness functions (§2.4), distance moved and distance / (energy + k), and
§4's proposal, injury penalised: distance / (energy + k + injury_weight x injury) (the env's
``info["safe_efficiency"]``, with its ``injury`` keyword on); then the directed objectives of
§1's commands, progress along a commanded heading or a turn in the body's frame at the start
time, over (energy + k) (:mod:`humanoid_crawl_env.directed`, the env's ``info`` of the same
names); and, on ``HumanoidCrawlNavigate-v0`` only, ``course_progress``: the metres of its
course closed (the env's ``info["course_progress"]``, issue 48: a navigation trainer's best is
the policy that gets furthest along the courses, not the one that moves furthest anywhere).
Higher is better for all, and none is negative."""

VARIATION_KEYS = ("start_noise", "reset_noise_scale", "terrain", "rough_amplitude", "rough_wavelength",
                  "slope_degrees", "friction_range", "pushes", "push_interval")
"""The env keywords of the varied environments (§4): what a robustness condition sets."""

def _nonzero(value: Any) -> bool:
    try:
        return bool(np.any(np.asarray(value, dtype=np.float64) != 0))
    except (TypeError, ValueError):  # not numbers: the env will refuse it, say it draws
        return True


_DRAWING_KEYS = {"start_noise": _nonzero, "reset_noise_scale": _nonzero, "terrain": lambda v: v == "rough",
                 "friction_range": lambda v: v is not None, "pushes": _nonzero}
"""The keywords with which an episode draws from its reset seed (a slope draws nothing)."""


MAX_EPISODE_SECONDS = 600.0
"""s, the longest accepted trial: 30x the paper's 20 s (§2.3); an open-loop controller's whole
action sequence is held in memory (600 s is 36,000 steps x 20 motors)."""

CRAWL_ENV_IDS = ("humanoid_crawl_env:HumanoidCrawl-v0", "HumanoidCrawl-v0")
"""The paper's env (§2.3), by its two ids."""
NAVIGATE_ENV_IDS = ("humanoid_crawl_env:HumanoidCrawlNavigate-v0", "HumanoidCrawlNavigate-v0")
"""The same body following a course of waypoints (:mod:`humanoid_crawl_env.navigate`), by its
two ids: without its ``waypoints`` keyword it draws a new course from each reset seed."""
TRUSTED_ENV_IDS = CRAWL_ENV_IDS + NAVIGATE_ENV_IDS
"""Env ids a file (best.json, run.json) may name without a flag: this package's envs, whose
ids import only ``humanoid_crawl_env``. An id of the form ``module:Name`` makes Gymnasium import
``module``, so a file naming any other could make the tool import any module."""


def check_env_id(env_id: Any, what: str, allowed: tuple[str, ...] = ()) -> None:
    """Refuse an env id from a file unless it is this package's or one the user allowed."""
    if env_id not in TRUSTED_ENV_IDS and env_id not in allowed:
        raise ValueError(f"{what} names env id {env_id!r}, which is not this package's "
                         f"({', '.join(TRUSTED_ENV_IDS)}); it is not imported. Pass --allow-env-id {env_id} "
                         f"if you trust it")


REWARD_ENV_KWARGS: tuple[str, ...] = ("energy_weight",)
"""The env keywords that change the reward (``reward = distance progress - energy_weight x
energy``, :class:`humanoid_crawl_env.HumanoidCrawlEnv`) and nothing else: not the physics, not
``info``'s distance, energy or efficiency, so not any fitness. A trainer that learns from the
reward may set them for its own training (:meth:`Problem.with_reward`); the problem is unchanged."""


@dataclass(frozen=True)
class Problem:
    """What every optimiser in a comparison is judged on: one environment, one trial length, one fitness."""

    env_id: str = "humanoid_crawl_env:HumanoidCrawl-v0"
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    """Keywords for the environment (friction, joint_strength, ...)."""
    episode_seconds: float = 20.0
    """Simulated seconds of one trial (§2.3: 20 s)."""
    fitness: str = "efficiency"
    """``"distance"`` (Fig. 4), ``"efficiency"`` = distance / (energy + k) (Fig. 7),
    ``"safe_efficiency"`` (§4, injury penalised) or a directed objective (``"forwards"``,
    ``"backwards"``, ``"sideways_left"``, ``"sideways_right"``, ``"turn_left"``, ``"turn_right"``:
    :mod:`humanoid_crawl_env.directed`); higher is better."""
    scenarios: int = 1
    """K: trials per controller evaluation, each from its own reset seed (its own start noise,
    ground, friction, pushes where the env keywords draw them); the fitness is their mean and
    all K are charged. See :mod:`optimizers.common.trials.scenarios` for the seeds. With
    ``engines``, K counts every engine's trials: K / E worlds, each met in all E engines."""
    engines: tuple[str, ...] = ()
    """Cross-engine (:mod:`optimizers.common.trials.cross_engine`): the physics engines every world of
    an evaluation is played in (``("pybullet", "mujoco")``), each with the same draws; empty
    (the default): one engine, the env's own (its ``engine`` keyword, PyBullet by default)."""
    engine_aggregate: str = "mean"
    """With ``engines``: how the fitness combines the engines' mean fitnesses, one of
    :data:`ENGINE_AGGREGATES` (``"mean"``, the issue's; ``"min"``, the worse engine's)."""

    def __post_init__(self) -> None:
        if self.fitness not in FITNESSES:
            raise ValueError(f"fitness must be one of {FITNESSES}; got {self.fitness!r}")
        if isinstance(self.scenarios, bool) or not isinstance(self.scenarios, int) or not 1 <= self.scenarios <= 100:
            raise ValueError(f"scenarios must be an integer in 1..100 (trials per evaluation); got {self.scenarios!r}")
        if isinstance(self.episode_seconds, bool) or not isinstance(self.episode_seconds, (int, float)) \
                or not (math.isfinite(self.episode_seconds) and self.episode_seconds > 0):
            raise ValueError(f"episode_seconds must be > 0; got {self.episode_seconds!r}")
        object.__setattr__(self, "env_kwargs", dict(self.env_kwargs))
        if self.fitness == "course_progress" and self.env_id in CRAWL_ENV_IDS:
            raise ValueError("fitness course_progress scores a course of waypoints: it needs the navigation env "
                             "(--env HumanoidCrawlNavigate-v0), not HumanoidCrawl-v0")
        self._check_engines()
        if self.fitness == "safe_efficiency":  # the env tallies injury only when asked to
            if not bool(self.env_kwargs.get("injury", True)):
                raise ValueError("fitness safe_efficiency needs the env's injury tally: drop injury=False")
            self.env_kwargs.setdefault("injury", True)
        if self.worlds > 1 and self.env_id in TRUSTED_ENV_IDS and not self.varied:
            trials = f"{self.worlds} worlds" if self.engines else f"{self.scenarios} trials"
            raise ValueError(f"scenarios={self.scenarios} needs a world that differs by reset seed (env keywords "
                             f"start_noise, terrain='rough', friction_range or pushes, e.g. --problem robust"
                             + ("; or no waypoints, so that each seed draws its course" if self.env_id in NAVIGATE_ENV_IDS
                                else "") + "): "
                             f"on this one the {trials} would be the same " + ("world" if self.engines else "trial"))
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
        if self.env_id in NAVIGATE_ENV_IDS and self.env_kwargs.get("waypoints") is not None:
            from humanoid_crawl_env.course import check_course, check_reach

            course = check_course(self.env_kwargs["waypoints"], "env keyword waypoints")
            check_reach(course, self.episode_seconds, "env keyword waypoints", "trial", knob="episode_seconds")

    def _check_engines(self) -> None:
        if not self.engines and self.engine_aggregate == "mean":
            return
        if isinstance(self.engines, str) or not isinstance(self.engines, (tuple, list)):
            raise ValueError(f"engines must be a list of physics engines; got {self.engines!r}")
        object.__setattr__(self, "engines", tuple(self.engines))
        if self.engine_aggregate not in ENGINE_AGGREGATES:
            raise ValueError(f"engine_aggregate must be one of {ENGINE_AGGREGATES}; got {self.engine_aggregate!r}")
        if not self.engines:
            raise ValueError(f"engine_aggregate={self.engine_aggregate!r} needs a cross-engine problem "
                             f"(engines, e.g. --problem cross-engine)")
        from humanoid_crawl_env.body_env import ENGINES

        if len(self.engines) < 2 or len(set(self.engines)) != len(self.engines) \
                or any(e not in ENGINES for e in self.engines):
            raise ValueError(f"engines must be two or more different engines of {ENGINES}; got {list(self.engines)}")
        if self.env_id not in CRAWL_ENV_IDS:  # the cross-engine evaluation is written for the paper's env
            raise ValueError(f"engines needs the paper's env ({CRAWL_ENV_IDS[0]}); got env id {self.env_id!r}")
        if "engine" in self.env_kwargs:
            raise ValueError(f"the cross-engine problem plays every world in each of {', '.join(self.engines)}: "
                             f"drop the env keyword engine={self.env_kwargs['engine']!r}")
        if self.scenarios % len(self.engines):
            raise ValueError(f"scenarios={self.scenarios} must be a multiple of the {len(self.engines)} engines "
                             f"({', '.join(self.engines)}): each world is played in every engine")

    def check(self) -> None:
        """Build the environment once (on a cross-engine problem, once in each engine), so a
        bad keyword, or an engine that is not installed, is one clear error before any run starts."""
        if self.engines:
            # the last engine first: the twin refuses what it lacks before PyBullet opens anything (a GUI window)
            for problem in reversed(self.engine_problems()):
                engine = problem.env_kwargs["engine"]
                try:
                    problem.make_env().close()
                except ImportError as e:  # the twin's says how to install it
                    raise ValueError(f"the cross-engine problem needs every engine of {', '.join(self.engines)}, "
                                     f"and {engine!r} is not installed: {e}") from None
                except TypeError as e:  # a keyword no engine has: the body's own __init__ refused it
                    raise ValueError(f"bad environment keywords {dict(self.env_kwargs)}: {_keyword_refusal(e)}") \
                        from None
                except (ValueError, RuntimeError) as e:
                    first = " ".join(str(e).split())
                    raise ValueError(f"the cross-engine problem needs env keywords every engine has "
                                     f"({', '.join(self.engines)}); engine {engine!r} refuses "
                                     f"{dict(self.env_kwargs)}: {first}") from None
            return
        try:
            self.make_env().close()
        except TypeError as e:
            raise ValueError(f"bad environment keywords {dict(self.env_kwargs)}: {_keyword_refusal(e)}") from None

    @property
    def worlds(self) -> int:
        """Reset seeds (worlds) per evaluation: K, or K / E on a cross-engine problem."""
        return self.scenarios // len(self.engines) if self.engines else self.scenarios

    def on_engine(self, engine: str) -> Problem:
        """A cross-engine problem's trials in one engine: its env on ``engine``, ``worlds`` scenarios."""
        if engine not in self.engines:
            raise ValueError(f"engine must be one of this problem's engines {self.engines}; got {engine!r}")
        return Problem(self.env_id, {**self.env_kwargs, "engine": engine}, self.episode_seconds, self.fitness,
                       self.worlds)

    def engine_problems(self) -> tuple[Problem, ...]:
        """:meth:`on_engine` of each engine, in order; ``(self,)`` on a one-engine problem."""
        return tuple(self.on_engine(e) for e in self.engines) if self.engines else (self,)

    @property
    def varied(self) -> bool:
        """Whether one of this package's env keywords draws the world from the reset seed, or the
        env is ``HumanoidCrawlNavigate-v0`` without a fixed course (``waypoints``), which draws
        its course from the seed."""
        if self.env_id in NAVIGATE_ENV_IDS and self.env_kwargs.get("waypoints") is None:
            return True
        return any(key in self.env_kwargs and drawn(self.env_kwargs[key]) for key, drawn in _DRAWING_KEYS.items())

    @property
    def stochastic(self) -> bool:
        """Whether trials differ by reset seed: a keyword draws from it, or (another env, which
        this package cannot look into) K > 1 says so."""
        return self.varied or self.worlds > 1

    @property
    def evaluation_seconds(self) -> float:
        """Simulated seconds one controller evaluation costs: K trials."""
        return self.episode_seconds * self.scenarios

    @property
    def energy_unit(self) -> str:
        """The unit of ``info["energy"]`` on this problem's body: ``"J"`` (the metabolic cost,
        Minetti & Alexander 1997) under ``actuation="muscle"``, else ``"N·m·s"`` (§3's torque x time)."""
        return "J" if self.env_kwargs.get("actuation") == "muscle" else "N·m·s"

    @property
    def control_hz(self) -> int:
        return int(self.env_kwargs.get("control_hz", 60))

    @property
    def episode_steps(self) -> int:
        """Control steps of one trial; ``episode_seconds`` is a whole number of them."""
        return int(round(self.episode_seconds * self.control_hz))

    def make_env(self, **overrides: Any) -> gym.Env:
        """The problem's environment, truncated after one trial (a cross-engine problem's: its
        first engine's, e.g. a trainer's own environments; its evaluations play every engine)."""
        if self.engines:
            return self.on_engine(self.engines[0]).make_env(**overrides)
        return gym.make(self.env_id, max_episode_steps=self.episode_steps, **{**self.env_kwargs, **overrides})

    def with_env_kwargs(self, **kwargs: Any) -> Problem:
        """This problem with some environment keywords changed (e.g. ``reset_noise_scale``); on
        a cross-engine problem, ``engine`` picks that engine's problem (:meth:`on_engine`: a
        cross-trained best replayed in one engine)."""
        if self.engines and "engine" in kwargs:
            rest = {k: v for k, v in kwargs.items() if k != "engine"}
            return self.on_engine(kwargs["engine"]).with_env_kwargs(**rest)
        return dataclasses.replace(self, env_kwargs={**self.env_kwargs, **kwargs})

    def with_reward(self, **kwargs: Any) -> Problem:
        """This problem with the reward of its environments changed, and nothing else: only
        :data:`REWARD_ENV_KWARGS` may be given (ValueError naming them otherwise). For a
        trainer's own training environments (PPO's ``reward_energy_weight``); the problem it is
        judged on, its fitness and its final evaluation, stays ``self``."""
        other = sorted(set(kwargs) - set(REWARD_ENV_KWARGS))
        if other:
            raise ValueError(f"only the reward's keywords ({', '.join(REWARD_ENV_KWARGS)}) may change for training; "
                             f"got {other}: they would change the problem itself")
        return self.with_env_kwargs(**kwargs)

    def to_dict(self) -> dict[str, Any]:
        d = {"env_id": self.env_id, "env_kwargs": dict(self.env_kwargs),
             "episode_seconds": self.episode_seconds, "fitness": self.fitness}
        d |= {"scenarios": self.scenarios} if self.scenarios != 1 else {}  # run.json of K = 1 as before
        if self.engines:  # and of one engine as before
            d |= {"engines": list(self.engines), "engine_aggregate": self.engine_aggregate}
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Problem:
        keys = ("env_id", "env_kwargs", "episode_seconds", "fitness", "scenarios", "engines", "engine_aggregate")
        return cls(**{k: d[k] for k in keys if k in d})

    @classmethod
    def preset(cls, name: str, **overrides: Any) -> Problem:
        """A named problem (:data:`PROBLEM_PRESETS`); ``env_kwargs`` in ``overrides`` are laid over its own."""
        if name not in PROBLEM_PRESETS:
            raise ValueError(f"problem must be one of {', '.join(PROBLEM_PRESETS)}; got {name!r}")
        base = dict(PROBLEM_PRESETS[name])
        env_kwargs = {**base.pop("env_kwargs", {}), **overrides.pop("env_kwargs", {})}
        return cls(**{**base, **overrides, "env_kwargs": env_kwargs})


ROBUST_ENV_KWARGS: dict[str, Any] = {
    "start_noise": [0.01, 0.1],
    "terrain": "rough",
    "friction_range": [0.5, 1.1],
    "pushes": 20.0,
    "contact_sensors": True,
}
"""The ``robust`` problem's world: every start nudged (up to 0.01 rad on each joint angle,
0.1 rad/s on each velocity: ten times the nudge that cost CMA-ES's best 70 % of its
efficiency), rough ground (heights spanning 6 cm, bumps about a metre apart, a new patch per seed), friction drawn
from 0.5 (wet tiles) to 1.1 (rubber on dry concrete) around the paper's 0.8, and a 20 N·s
push (0.3 m/s to the whole body) every 4 s or so. The observation also carries the ground
contacts of head, hands, feet and back (``contact_sensors``), so that closed-loop controllers
(PPO, the GA's sensory graphs) can feel the ground they cannot predict; open-loop ones never
read it, and it changes no physics."""

ROBUST_SCENARIOS = 3
"""K of the ``robust`` problem. Each evaluation costs K trials, so K trades generations for
a less noisy fitness: at the ``quick`` budget K = 3 leaves the GA (100 trials a generation,
survivors re-evaluated on each generation's scenarios) 5 generations and CMA-ES (18) 27; the
mean of 3 scenarios has 1/1.7 of the spread of one. A larger K suits larger budgets
(``--scenarios``)."""

ENGINE_AGGREGATES = ("mean", "min")
"""How a cross-engine fitness combines the engines' mean fitnesses: ``mean`` (the default: the
mean over every trial, each engine weighing the same; a gait is paid for what it does on
average over the engines, as the K scenarios of one engine are) or ``min`` (the worse engine's:
the maximin of robust optimisation, Ben-Tal, El Ghaoui & Nemirovski (2009), *Robust
Optimization*, ch. 1; it pays only for the part of a gait that survives in both, and is blind
to gains in the better engine)."""

CROSS_ENGINES = ("pybullet", "mujoco")
"""The ``cross-engine`` problem's engines: the paper's (PyBullet) and the MuJoCo twin."""

CROSS_ENGINE_SCENARIOS = 4
"""K of the ``cross-engine`` problem: two worlds (reset seeds), each played in both engines.
Each world in both engines with the same draws (common random numbers across engines, as
across controllers) makes the engines' difference the only difference; K = 3 (the ``robust``
problem's) does not split in two, and 2 x 2 is the split nearest it: an evaluation costs 80
simulated s against the robust problem's 60, so the GA gets 3/4 of its generations. More worlds
suit larger budgets (``--scenarios 6``: three worlds)."""

PROBLEM_PRESETS: dict[str, dict[str, Any]] = {
    "paper": {},
    "robust": {"env_kwargs": ROBUST_ENV_KWARGS, "scenarios": ROBUST_SCENARIOS},
    "cross-engine": {"env_kwargs": ROBUST_ENV_KWARGS, "scenarios": CROSS_ENGINE_SCENARIOS, "engines": CROSS_ENGINES},
}
"""Named problems: ``paper`` (the default: the paper's flat, deterministic trials, §2.3),
``robust`` (§4's "more varied environments": :data:`ROBUST_ENV_KWARGS`, K =
:data:`ROBUST_SCENARIOS`) and ``cross-engine`` (§4's varied environments and its "trustworthy
simulator" at once: the robust worlds, each played in PyBullet and in the MuJoCo twin, K =
:data:`CROSS_ENGINE_SCENARIOS` trials). Each takes ``--fitness``, ``--env-kw`` and
``--scenarios`` on top (and ``cross-engine`` ``--engine-aggregate``)."""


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


DIVERGED_FITNESS = 0.0
"""The fitness of a trial whose physics diverged (the env's ``info["diverged"]``: a non-finite
or impossible state, the episode ``terminated``): the least any trial scores, since distance
(and so efficiency) is never negative, so a diverged trial never ranks above a real gait, and
an optimiser cannot learn to exploit an engine fault (the paper's §3 drop at generation 69)."""


@dataclass(frozen=True)
class EpisodeResult:
    """The paper's measures of one trial, and what it cost. ``terminated``: the physics diverged
    (the only way this env ends an episode early); then ``fitness`` is :data:`DIVERGED_FITNESS`
    and ``reason`` says what broke."""

    fitness: float
    distance: float
    energy: float
    efficiency: float
    sim_seconds: float
    terminated: bool = False
    reason: str = ""

    def to_dict(self) -> dict[str, Any]:
        """The measures as a ``best.json`` or curve records them (``reason`` only when there is one)."""
        d = dataclasses.asdict(self)
        if not d["reason"]:
            del d["reason"]
        return d


def _keyword_refusal(error: TypeError) -> str:
    """The env's refusal of a keyword in one line, without what Gymnasium's registry appends
    (`... was raised from the environment creator for ID with kwargs (...)`, the keywords again)."""
    return " ".join(str(error).split()).split(" was raised from the environment creator")[0]

