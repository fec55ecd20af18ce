"""CMA-ES (pycma) on a fixed bank of oscillators at whole multiples of 1 Hz: the black-box baseline.

The paper's GA (§2.2-2.4) evolves the *topology* of an oscillator graph: which oscillators
exist, at what frequency and phase, and which motors they drive with what weight. CMA-ES
searches a fixed-length real vector instead, so here the topology is fixed and dense: an
:class:`OscillatorBankController` with one sine and one cosine oscillator at every harmonic
``k = 1 .. H`` of the base frequency (1 Hz, §2.4's "integral frequencies"), an optional
constant, and a dense weight from each of them to each of the 20 motors.

Why this searches the same family of gaits as the GA with integral frequencies: a GA
oscillator node of integral frequency ``k`` Hz and phase ``offset`` contributes, through an
edge of weight ``w``, ``w sin(2 pi k t + offset) = (w cos offset) sin(2 pi k t) + (w sin offset)
cos(2 pi k t)`` to its motor. Summed over any number of nodes and edges, every integral-frequency
GA controller with frequencies up to ``H`` Hz is therefore *exactly* one bank controller (a
truncated Fourier series with period 1 s per motor), and every bank controller is a GA graph.
A node the rounding sends to 0 Hz gives the constant ``w sin(offset)``: that is the bank's
constant term. The parametrisation is linear in the weights, so the search space has no
redundancy (the GA's many graphs for one gait collapse to one point), which suits CMA-ES.

pycma is used through its ask/tell interface (:class:`cma.CMAEvolutionStrategy`); it
minimises, so it is told ``-fitness``. Randomness: pycma's ``seed`` option only seeds NumPy's
*global* generator (and only when its ``randn`` option is ``np.random.randn``), and an unpickled
pycma object then draws from a frozen copy of that global generator, so a checkpointed run
would not continue like an uninterrupted one. We therefore give pycma its own ``randn``, a
private generator seeded from the run's seed (:class:`PrivateNormal`), and ``seed=nan``
("do nothing"): pycma never reads or reseeds the global generator, and the whole state,
generator included, is in this object's pickle.

References: N. Hansen, "The CMA Evolution Strategy: A Tutorial", arXiv:1604.00772 (2016);
R. Ros and N. Hansen, "A Simple Modification in CMA-ES Achieving Linear Time and Space
Complexity" (sep-CMA-ES), PPSN X (2008); pycma, https://github.com/CMA-ES/pycma.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, ClassVar

import cma
import numpy as np

from humanoid_crawl_env.body import NUM_MOTORS

from .api import AskTellOptimizer, OpenLoopController, OptimizerConfig, Problem

TWO_PI = 2.0 * math.pi


class OscillatorBankController(OpenLoopController):
    """Motor ``j`` at time ``t`` (s) receives a Fourier series with period ``1 / base_frequency_hz``::

        action_j(t) = offset_j + sum_{k=1..H} ( sine_jk sin(2 pi k f0 t) + cosine_jk cos(2 pi k f0 t) )

    with ``f0 = base_frequency_hz`` (1 Hz, §2.4) and ``H = harmonics``. The env clips the action
    to [-1, 1] and scales it by the motor strength (N·m). Open-loop: the observation is ignored.

    JSON layout (``to_dict``)::

        {"base_frequency_hz": 1.0, "harmonics": 3,
         "offset": [20 numbers], "sine": [20 lists of H], "cosine": [20 lists of H]}

    where ``sine[j][k-1]`` is motor ``j``'s weight on harmonic ``k``.
    """

    kind: ClassVar[str] = "oscillator_bank"

    def __init__(self, offset: np.ndarray, sine: np.ndarray, cosine: np.ndarray,
                 base_frequency_hz: float = 1.0) -> None:
        self.offset = np.array(offset, dtype=np.float64).reshape(NUM_MOTORS)
        self.sine = np.array(sine, dtype=np.float64).reshape(NUM_MOTORS, -1)
        self.cosine = np.array(cosine, dtype=np.float64).reshape(NUM_MOTORS, -1)
        if self.sine.shape != self.cosine.shape:
            raise ValueError(f"sine {self.sine.shape} and cosine {self.cosine.shape} weights differ in shape")
        if not (math.isfinite(base_frequency_hz) and base_frequency_hz > 0):
            raise ValueError(f"base_frequency_hz must be > 0; got {base_frequency_hz!r}")
        for name in ("offset", "sine", "cosine"):
            if not np.isfinite(getattr(self, name)).all():
                raise ValueError(f"{name} weights must be finite")
        self.base_frequency_hz = float(base_frequency_hz)
        self._multiples = np.arange(1, self.harmonics + 1, dtype=np.float64)

    @property
    def harmonics(self) -> int:
        """H, the highest multiple of the base frequency in the bank."""
        return self.sine.shape[1]

    def actions(self, times: np.ndarray) -> np.ndarray:
        """(len(times), 20) actions at ``times`` (s), computed at once."""
        t = np.asarray(times, dtype=np.float64).reshape(-1)
        # The position within the base cycle, in cycles: exact periodicity, and no loss of
        # precision of sin(2 pi k f0 t) at large t.
        cycle = np.mod(self.base_frequency_hz * t, 1.0)
        angle = TWO_PI * np.multiply.outer(cycle, self._multiples)  # (T, H), rad
        return self.offset + np.sin(angle) @ self.sine.T + np.cos(angle) @ self.cosine.T

    def to_dict(self) -> dict[str, Any]:
        return {"base_frequency_hz": self.base_frequency_hz, "harmonics": self.harmonics,
                "offset": self.offset.tolist(), "sine": self.sine.tolist(), "cosine": self.cosine.tolist()}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> OscillatorBankController:
        controller = cls(np.array(d["offset"], dtype=np.float64), np.array(d["sine"], dtype=np.float64),
                         np.array(d["cosine"], dtype=np.float64), float(d.get("base_frequency_hz", 1.0)))
        if "harmonics" in d and int(d["harmonics"]) != controller.harmonics:
            raise ValueError(f"harmonics is {d['harmonics']} but the weights have {controller.harmonics}")
        return controller

    # -- the search vector ----------------------------------------------------------------------

    @staticmethod
    def dimension(harmonics: int, constant_term: bool) -> int:
        """Length of the search vector: 20 x (2 H + 1) with the constant, 20 x 2 H without."""
        return NUM_MOTORS * (2 * harmonics + int(constant_term))

    @classmethod
    def from_vector(cls, x: np.ndarray, harmonics: int, constant_term: bool,
                    base_frequency_hz: float = 1.0) -> OscillatorBankController:
        """The controller of search vector ``x`` = [offset (20, if constant_term), sine (20 x H), cosine (20 x H)]."""
        x = np.asarray(x, dtype=np.float64)
        if x.shape != (cls.dimension(harmonics, constant_term),):
            raise ValueError(f"search vector must have {cls.dimension(harmonics, constant_term)} entries; "
                             f"got shape {x.shape}")
        n = NUM_MOTORS * harmonics
        offset = x[:NUM_MOTORS] if constant_term else np.zeros(NUM_MOTORS)
        rest = x[NUM_MOTORS:] if constant_term else x
        return cls(offset, rest[:n].reshape(NUM_MOTORS, harmonics), rest[n:].reshape(NUM_MOTORS, harmonics),
                   base_frequency_hz)

    def to_vector(self, constant_term: bool) -> np.ndarray:
        """Inverse of :meth:`from_vector`."""
        parts = ([self.offset] if constant_term else []) + [self.sine.ravel(), self.cosine.ravel()]
        return np.concatenate(parts)

    def __repr__(self) -> str:
        return f"OscillatorBankController(harmonics={self.harmonics}, base_frequency_hz={self.base_frequency_hz})"


class PrivateNormal:
    """pycma's ``randn`` option: ``randn(*shape)`` standard normal samples from a private
    generator (PCG64 seeded by ``seed``), never NumPy's global one. Pickles with its state."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def __call__(self, *shape: int) -> np.ndarray:
        return self.rng.standard_normal(shape)


@dataclass
class CMAConfig(OptimizerConfig):
    """Options of :class:`CMAES`. The defaults are pycma's, except where a comment says why not."""

    population_size: int | None = None
    """Controllers per generation (pycma's ``popsize``). None: pycma's default 4 + 3 ln(n), 18
    for the default n = 140 parameters; 100 for a like-for-like run with the GA (§2.3)."""
    sigma0: float = 0.3
    """Initial step size, in units of a weight. pycma advises that the optimum lie within
    about x0 +- 3 sigma0; the mean starts at 0 (no torque) and the weights are bounded to
    [-1, 1], so sigma0 is about a third of that half-width."""
    bounds: tuple[float, float] | None = (-1.0, 1.0)
    """Box on every weight (pycma's ``bounds``, handled by its BoundTransform). An action of
    1 is already the motor's full strength and the env clips beyond it, so a weight beyond
    +-1 mostly buys saturated, flat-fitness bang-bang torques. None: unbounded."""
    diagonal: bool = False
    """Sep-CMA-ES (pycma's ``CMA_diagonal=True``): a diagonal covariance, learnt in about n
    instead of n^2 / 2 evaluations; for large ``harmonics`` or short budgets."""
    harmonics: int = 3
    """H: the bank has oscillators at 1, 2, ..., H times ``base_frequency_hz``. 3 covers a 1 Hz
    gait cycle with 2 and 3 Hz components (the paper's example oscillator is 2 Hz, §2.2) with
    n = 140 parameters; every extra harmonic adds 40."""
    constant_term: bool = True
    """Include a constant torque per motor: the 0 Hz oscillator that integral rounding makes of
    any GA node below 0.5 Hz (§2.4); it lets a gait hold a posture (say, a bent waist)."""
    base_frequency_hz: float = 1.0
    """Hz, the global movement frequency of the integral constraint (§2.4: 1 Hz)."""
    cma_options: dict[str, Any] = field(default_factory=dict)
    """Further pycma options, passed as they are (see ``cma.CMAOptions()``), e.g.
    ``{"CMA_active": False}``. ``seed``, ``randn`` and the verbosity options are ours."""

    def __post_init__(self) -> None:
        if self.population_size is not None and (not isinstance(self.population_size, int)
                                                 or self.population_size < 2):
            raise ValueError(f"population_size must be None or an integer >= 2; got {self.population_size!r}")
        if not (math.isfinite(self.sigma0) and self.sigma0 > 0):
            raise ValueError(f"sigma0 must be > 0; got {self.sigma0!r}")
        if not isinstance(self.harmonics, int) or self.harmonics < 1:
            raise ValueError(f"harmonics must be an integer >= 1; got {self.harmonics!r}")
        if self.bounds is not None:
            low, high = (float(b) for b in self.bounds)
            if not low < high:
                raise ValueError(f"bounds must be (low, high) with low < high; got {self.bounds!r}")
            self.bounds = (low, high)
        reserved = sorted(set(self.cma_options) & set(_RESERVED_OPTIONS))
        if reserved:
            raise ValueError(f"cma_options may not set {reserved}: the optimizer sets them "
                             f"(seeding from the run's seed, no console output, no files)")


_RESERVED_OPTIONS = ("seed", "randn", "verbose", "verb_disp", "verb_log", "verb_plot", "verb_time",
                     "verb_filenameprefix", "popsize", "bounds", "CMA_diagonal")


class CMAES(AskTellOptimizer):
    """CMA-ES (pycma's ask/tell) over the weights of a fixed oscillator bank (:class:`OscillatorBankController`).

    One :meth:`ask` is one pycma generation. The whole object pickles (pycma's
    ``CMAEvolutionStrategy`` and its private generator included): the harness checkpoints it
    after each :meth:`tell`, and a run continued from that pickle gives exactly the results
    of an uninterrupted one. pycma prints nothing and writes no files. The search starts
    from all weights 0 (no torque), so the run's seed enters only through pycma's sampling.
    """

    description = "CMA-ES (pycma) on a dense bank of 1, 2, ..., H Hz oscillators driving the 20 motors."
    Config = CMAConfig
    PRESETS: ClassVar[dict[str, dict[str, Any]]] = {
        "pop100": {"population_size": 100},  # like-for-like with the GA's 100 per generation (§2.3)
        "sep": {"diagonal": True},
    }
    SMOKE_OPTIONS: ClassVar[dict[str, Any]] = {"population_size": 6, "harmonics": 2}

    def __init__(self, config: CMAConfig, problem: Problem, seed: int) -> None:
        super().__init__(config, problem, seed)
        if not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be an integer >= 0; got {seed!r}")
        self.dimension = OscillatorBankController.dimension(config.harmonics, config.constant_term)
        options: dict[str, Any] = {
            **config.cma_options,
            "randn": PrivateNormal(int(seed)),
            "seed": float("nan"),  # pycma: "np.nan means do nothing" to NumPy's global generator
            "CMA_diagonal": bool(config.diagonal),
            "bounds": list(config.bounds) if config.bounds is not None else [None, None],
            "verbose": -9, "verb_disp": 0, "verb_log": 0, "verb_plot": 0, "verb_time": False,
        }
        if config.population_size is not None:
            options["popsize"] = config.population_size
        self.es = cma.CMAEvolutionStrategy(np.zeros(self.dimension), config.sigma0, options)
        self._asked: list[np.ndarray] = []

    @property
    def population_size(self) -> int:
        return int(self.es.popsize)

    def controller(self, x: np.ndarray) -> OscillatorBankController:
        """The controller of search vector ``x``."""
        c = self.config
        return OscillatorBankController.from_vector(x, c.harmonics, c.constant_term, c.base_frequency_hz)

    def ask(self) -> list[OscillatorBankController]:
        self._asked = [np.array(x, dtype=np.float64) for x in self.es.ask()]
        return [self.controller(x) for x in self._asked]

    def tell(self, controllers: list[OscillatorBankController], fitness: list[float]) -> dict[str, float]:
        if not self._asked:
            raise RuntimeError("tell() without a pending ask()")
        if len(controllers) != len(self._asked) or len(fitness) != len(self._asked):
            raise ValueError(f"tell() needs the {len(self._asked)} controllers of the last ask() and one "
                             f"fitness each; got {len(controllers)} controllers and {len(fitness)} fitnesses")
        for i, (controller, x) in enumerate(zip(controllers, self._asked)):
            if not np.array_equal(controller.to_vector(self.config.constant_term), x):
                raise ValueError(f"controller {i} is not the one the last ask() returned at that position")
        f = np.asarray(fitness, dtype=np.float64)
        finite = np.isfinite(f)
        # pycma minimises. A failed trial (NaN) ranks with the worst, not at pycma's median.
        worst = float(-f[finite].min()) if finite.any() else 0.0
        losses = np.where(finite, -f, worst)
        self.es.tell(self._asked, losses.tolist())
        self._asked = []
        return {"sigma": float(self.es.sigma),
                "mean_fitness": float(f[finite].mean()) if finite.any() else float("nan")}
