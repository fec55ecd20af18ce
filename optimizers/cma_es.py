"""CMA-ES (pycma) on a fixed bank of oscillators at whole multiples of 1 Hz: the black-box baseline.

The paper's GA (§2.2-2.4) evolves the *topology* of an oscillator graph: which oscillators
exist, at what frequency and phase, and which motors they drive with what weight. CMA-ES
searches a fixed-length real vector instead, so here the topology is fixed and dense: an
:class:`~optimizers.common.OscillatorBank` with one sine and one cosine oscillator at every harmonic ``k = 1 .. H``
of the base frequency (1 Hz, §2.4's "integral frequencies"), an optional constant, and a
dense weight from each of them to each of the 20 motors. The search vector is those weights.

The controllers CMA-ES hands out, and saves as ``best.json``, are the GA's own kind: an
``oscillator_graph`` whose fixed graph is the bank (:class:`optimizers.common.OscillatorBank`,
whose docstring shows that a bank of harmonics up to ``H`` Hz is exactly the family of the
GA's integral-frequency gaits up to ``H`` Hz), so they load and replay exactly like the GA's.
The parametrisation is linear in the weights, with no redundancy, which suits CMA-ES.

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
from dataclasses import dataclass, field
from typing import Any, ClassVar

import cma
import numpy as np

from humanoid_crawl_env.action_layout import layout_for
from optimizers.common import (AskTellOptimizer, Budget, Constraints, OptimizerConfig, OscillatorBank,
                               OscillatorGraphController, Problem)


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
    """CMA-ES (pycma's ask/tell) over the weights of a fixed oscillator bank (:class:`OscillatorBank`).

    One :meth:`ask` is one pycma generation, handed out as the GA's ``oscillator_graph``
    controllers (:meth:`OscillatorBank.controller`). The whole object pickles (pycma's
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
    CONTROLLER_KINDS: ClassVar[tuple[str, ...]] = ("oscillator_graph",)

    def __init__(self, config: CMAConfig, problem: Problem, seed: int, budget: Budget | None = None) -> None:
        super().__init__(config, problem, seed, budget)
        if not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be an integer >= 0; got {seed!r}")
        self.layout = layout_for(problem.env_kwargs)
        """What the bank drives: the problem's body's outputs (20 motors, or 46 muscles)."""
        self.dimension = OscillatorBank.dimension(config.harmonics, config.constant_term, self.layout.size)
        self._topology = OscillatorBank.topology(config.harmonics, config.constant_term,
                                                 config.base_frequency_hz, self.layout.size)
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
        self._solutions: list[np.ndarray] = []

    @property
    def population_size(self) -> int:
        return int(self.es.popsize)

    def bank(self, x: np.ndarray) -> OscillatorBank:
        """The oscillator bank of search vector ``x``."""
        c = self.config
        return OscillatorBank.from_vector(x, c.harmonics, c.constant_term, c.base_frequency_hz, self.layout)

    def controller(self, x: np.ndarray) -> OscillatorGraphController:
        """The controller of search vector ``x``: the bank as the GA's oscillator graph."""
        return self.bank(x).controller()

    def _ask(self) -> list[OscillatorGraphController]:
        """One pycma generation (the base class hands the same batch out until it is told)."""
        self._solutions = [np.array(x, dtype=np.float64) for x in self.es.ask()]
        return [self.controller(x) for x in self._solutions]

    def _tell(self, controllers: list[OscillatorGraphController], fitness: list[float]) -> dict[str, float]:
        """pycma minimises: it is told ``-fitness`` (the base class checked the controllers and
        that every fitness is finite)."""
        for i, (controller, x) in enumerate(zip(controllers, self._solutions)):
            if not self._is_controller_of(controller, x):
                raise ValueError(f"controller {i} is not the one the last ask() returned at that position")
        f = np.asarray(fitness, dtype=np.float64)
        self.es.tell(self._solutions, (-f).tolist())
        self._solutions = []
        return {"sigma": float(self.es.sigma), "mean_fitness": float(f.mean())}

    def _is_controller_of(self, controller: Any, x: np.ndarray) -> bool:
        """Whether ``controller`` is the bank graph of search vector ``x`` (its edge weights are ``x``)."""
        if not isinstance(controller, OscillatorGraphController):
            return False
        g = controller.graph
        fixed = (g.frequencies_hz, g.offsets_rad, g.sources, g.targets)
        return (controller.constraints == Constraints() and np.array_equal(g.weights, x)
                and all(a.shape == b.shape and np.array_equal(a, b) for a, b in zip(fixed, self._topology)))
