"""The paper's evolution (§2.3) with its variants (§2.4), as the ask/tell optimiser ``ga``.

"The evolution was always performed on populations of 100 controllers for 100 generations.
[...] The 20 survivors of each generation each went on to the next generation, along with
four mutated offspring each. There was no crossover mutation." (§2.3)

Generation 0 is ``population_size`` random graphs. After each :meth:`~OscillatorGA.tell`,
the survivors and the new controllers are ranked together by fitness (higher is better;
a tie goes to the one ranked or asked first, so survivors keep their place over offspring
of equal fitness; NaN ranks last), the best ``survivors`` are kept, and each gets
``offspring_per_survivor`` mutated offspring. The simulation is deterministic (the env is
bit-identical after every reset), so a survivor's fitness is already known: it is
remembered and never simulated again, and each later :meth:`~OscillatorGA.ask` returns only
the new offspring (80 with the defaults, instead of 100). The paper lost fitness at
generation 69 to a physics-engine fault (§3); a deterministic re-simulation cannot.

With ``annealing`` (§2.4), the offspring of generation ``g`` are mutated at temperature
``initial_temperature x temperature_decay ** g`` (2.0 x 0.98^g: 2.0 for the first offspring,
about 0.27 by generation 99), which multiplies every mutation probability (capped at 1) and
magnitude; without it the temperature is 1.
"""

from __future__ import annotations

import math
import statistics
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..api import AskTellOptimizer, OpenLoopController, OptimizerConfig, Problem, config_from_dict
from .constraints import SYMMETRIES, Constraints
from .genome import OscillatorGraph, OscillatorGraphController
from .mutation import mutate, random_graph
from .presets import PRESET_FITNESS, PRESETS


@dataclass
class GAConfig(OptimizerConfig):
    """The oscillator-graph GA. Defaults are the paper's where it gives a value (§ cited);
    where it is silent, the reason for the choice follows the default."""

    # -- evolution (§2.3) --
    population_size: int = 100
    """Controllers per generation (§2.3: 100); must equal survivors x (1 + offspring_per_survivor)."""
    generations: int = 100
    """Generations to run (§2.3: 100); after the last one ``ask`` returns no controllers."""
    survivors: int = 20
    """The best this many of each generation go on to the next (§2.3: 20)."""
    offspring_per_survivor: int = 4
    """Mutated offspring of each survivor (§2.3: 4). No crossover."""

    # -- initial random graphs (the paper gives none) --
    initial_nodes: int = 4
    """Oscillators in a generation-0 graph. A few, so that trunk, arms and legs can start on
    different rhythms, and few enough that evolution grows the graph (one node per ten
    mutations, §2.2) rather than having to prune it."""
    initial_edges_per_node: int = 3
    """Edges from each initial oscillator, to different random motors. Like the paper's
    example of one node flapping both shoulders (§2.2), each rhythm drives a few joints;
    4 x 3 = 12 edges move about half the body, so generation 0 already spreads in fitness."""
    initial_frequency_min_hz: float = 0.25
    """Hz, lower end of the uniform frequency of initial and new nodes."""
    initial_frequency_max_hz: float = 3.0
    """Hz, upper end. 0.25-3 Hz spans the cycles of crawling and walking (about 0.5-2 Hz
    for a human); faster, 50 N·m barely swings a limb against its inertia."""
    max_frequency_hz: float = 5.0
    """Hz; mutation clips frequencies to [0, this]. Far below the 30 Hz Nyquist limit of the
    60 Hz control, and already beyond what the limbs follow; 0 Hz is a held torque (a pose)."""
    initial_weight: float = 1.0
    """Initial edge weights are uniform in [-this, this]: a single edge can use a motor's
    whole range (the env clips the output to [-1, 1], i.e. full strength)."""

    # -- mutation (§2.2) --
    parameter_change_probability: float = 0.2
    """Chance that each edge weight and each node parameter changes in one mutation (§2.2: 20%)."""
    edge_move_probability: float = 0.1
    """Chance per mutation that an edge moves one of its ends to another node (§2.2: 10%)."""
    new_node_probability: float = 0.1
    """Chance per mutation of a new hidden node with one random edge (§2.2: 10%)."""
    new_edge_probability: float = 0.1
    """Chance per mutation of a new edge from a hidden node to a motor (§2.2: 10%)."""
    weight_sigma: float = 0.2
    """Standard deviation of a weight change, and of a new edge's weight. A fifth of the action
    range (10 N·m at the default 50 N·m): a visible change of one joint's swing that seldom undoes
    the parent's gait; annealed it runs from 0.4 down to about 0.05, for fine tuning."""
    frequency_sigma_hz: float = 0.25
    """Hz, standard deviation of a frequency change. A quarter of the 1 Hz base: it retunes a
    rhythm by a fraction of a gait cycle; under integral frequencies the gene drifts and
    crosses to the next whole Hz after a few changes (about one in three at temperature 2)."""
    offset_sigma_rad: float = math.pi / 4
    """rad, standard deviation of an offset (phase) change: an eighth of a cycle, enough to
    retime one oscillator against the others without flipping it to the opposite phase."""

    # -- simulated annealing (§2.4) --
    annealing: bool = False
    """Scale every mutation probability and magnitude by a falling temperature (§2.4)."""
    initial_temperature: float = 2.0
    """Temperature of generation 0's offspring (§2.4: 2.0)."""
    temperature_decay: float = 0.98
    """Factor per generation (§2.4: 0.98; 2.0 x 0.98^99 is about 0.27)."""

    # -- search-space constraints (§2.4) --
    integral_frequencies: bool = False
    """Round oscillator frequencies to whole multiples of ``frequency_base_hz`` (§2.4)."""
    frequency_base_hz: float = 1.0
    """Hz, the global movement frequency of the integral constraint (§2.4: 1 Hz)."""
    symmetry: str = "none"
    """``none``, ``symmetric`` (right torque = left) or ``antisymmetric`` (right = minus left) (§2.4)."""

    def __post_init__(self) -> None:
        ints = ("population_size", "generations", "survivors", "offspring_per_survivor",
                "initial_nodes", "initial_edges_per_node")
        for name in ints:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1; got {value!r}")
        if self.population_size != self.survivors * (1 + self.offspring_per_survivor):
            raise ValueError(f"population_size ({self.population_size}) must equal survivors x "
                             f"(1 + offspring_per_survivor) = {self.survivors * (1 + self.offspring_per_survivor)}")
        for name in ("parameter_change_probability", "edge_move_probability", "new_node_probability",
                     "new_edge_probability"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name} must be in [0, 1]; got {getattr(self, name)!r}")
        for name in ("weight_sigma", "frequency_sigma_hz", "offset_sigma_rad", "initial_weight",
                     "initial_frequency_min_hz", "max_frequency_hz", "initial_temperature", "temperature_decay"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) >= 0):
                raise ValueError(f"{name} must be a finite number >= 0; got {getattr(self, name)!r}")
        if not (self.initial_frequency_min_hz <= self.initial_frequency_max_hz <= self.max_frequency_hz):
            raise ValueError("need initial_frequency_min_hz <= initial_frequency_max_hz <= max_frequency_hz; got "
                             f"{self.initial_frequency_min_hz}, {self.initial_frequency_max_hz}, {self.max_frequency_hz}")
        if self.symmetry not in SYMMETRIES:
            raise ValueError(f"symmetry must be one of {SYMMETRIES}; got {self.symmetry!r}")
        Constraints(self.integral_frequencies, self.frequency_base_hz, self.symmetry)  # checks the base

    @property
    def constraints(self) -> Constraints:
        return Constraints(self.integral_frequencies, self.frequency_base_hz, self.symmetry)


class OscillatorGA(AskTellOptimizer):
    """The oscillator-graph genetic algorithm of Rosen (2008), §2.2-2.4.

    ``ask`` returns the controllers not yet simulated (the whole population in generation 0,
    only the new offspring after it); ``tell`` ranks them together with the remembered
    survivors and breeds the next offspring. All randomness comes from one
    ``numpy.random.Generator`` seeded by ``seed``; the object pickles, and an unpickled copy
    continues exactly as the original would.
    """

    name: ClassVar[str] = "ga"
    description: ClassVar[str] = ("The paper's oscillator-graph GA (Rosen 2008): mutation only, 20 survivors "
                                  "x 4 offspring; presets for annealing, integral frequencies, (anti)symmetry.")
    Config: ClassVar[type[OptimizerConfig]] = GAConfig
    PRESETS: ClassVar[dict[str, dict[str, Any]]] = PRESETS
    PRESET_FITNESS: ClassVar[dict[str, str]] = PRESET_FITNESS
    SMOKE_OPTIONS: ClassVar[dict[str, Any]] = {"population_size": 10, "survivors": 2, "offspring_per_survivor": 4}
    """A population of 10 (2 survivors x (1 + 4)): generation 0 is 10 trials, each later one 8."""

    def __init__(self, config: GAConfig | None, problem: Problem, seed: int) -> None:
        config = GAConfig() if config is None else config
        super().__init__(config, problem, seed)
        self.config: GAConfig = config
        self.constraints = config.constraints
        self.rng = np.random.default_rng(seed)
        self.generation = 0
        """Generations told so far."""
        self._survivors: list[tuple[OscillatorGraphController, float]] = []
        free = self.constraints.free_motors
        self._pending: list[OscillatorGraphController] = [
            self._controller(random_graph(self.rng, config, free)) for _ in range(config.population_size)]

    @classmethod
    def preset(cls, name: str, **overrides: Any) -> GAConfig:
        """The config of preset ``name`` (see :mod:`.presets`), with ``overrides``."""
        if name not in cls.PRESETS:
            raise ValueError(f"unknown preset {name!r}; available: {sorted(cls.PRESETS)}")
        return config_from_dict(GAConfig, {**cls.PRESETS[name], **overrides})  # type: ignore[return-value]

    def _controller(self, graph: OscillatorGraph) -> OscillatorGraphController:
        return OscillatorGraphController(graph, self.constraints)

    def temperature(self, generation: int) -> float:
        """The temperature the offspring of ``generation``'s survivors are mutated at (§2.4)."""
        if not self.config.annealing:
            return 1.0
        return self.config.initial_temperature * self.config.temperature_decay ** generation

    @property
    def done(self) -> bool:
        """Whether all ``generations`` have been told."""
        return self.generation >= self.config.generations

    @property
    def survivors(self) -> list[tuple[OscillatorGraphController, float]]:
        """The current survivors and their remembered fitness, best first."""
        return list(self._survivors)

    @property
    def best_controller(self) -> OscillatorGraphController | None:
        return self._survivors[0][0] if self._survivors else None

    @property
    def best_fitness(self) -> float:
        return self._survivors[0][1] if self._survivors else -math.inf

    def ask(self) -> list[OpenLoopController]:
        """The controllers to simulate next: every one in generation 0, then only the new
        offspring (survivors are never simulated again). Empty when the run is done.
        Asking again before ``tell`` returns the same controllers."""
        return list(self._pending)

    def tell(self, controllers: list[OpenLoopController], fitness: list[float]) -> dict[str, float]:
        """Rank the asked controllers with the survivors, keep the best, breed the next offspring.

        Returns statistics of the whole population (survivors included) for the curve line:
        ``population_mean``, ``population_median``, ``population_best``, ``temperature`` (the
        one this generation's offspring are mutated at), ``best_nodes`` and ``best_edges``.
        """
        pending = self._pending
        if not pending:
            raise ValueError("nothing was asked: the run is done" if self.done else "tell() without ask()")
        if len(controllers) != len(pending) or len(fitness) != len(pending):
            raise ValueError(f"tell() needs the {len(pending)} asked controllers and one fitness each; "
                             f"got {len(controllers)} controllers and {len(fitness)} fitnesses")
        for i, (told, asked) in enumerate(zip(controllers, pending)):
            if told is not asked and (not isinstance(told, OscillatorGraphController)
                                      or told.to_dict() != asked.to_dict()):
                raise ValueError(f"controller {i} told is not controller {i} asked; tell them in ask order")
        values = [float(f) for f in fitness]
        ranked_values = [-math.inf if math.isnan(v) else v for v in values]

        pool = self._survivors + list(zip(pending, ranked_values))
        order = sorted(range(len(pool)), key=lambda i: (-pool[i][1], i))  # ties: the earlier one first
        self._survivors = [pool[i] for i in order[: self.config.survivors]]

        temperature = self.temperature(self.generation)
        self.generation += 1
        self._pending = [] if self.done else self._breed(temperature)

        population = [f for _, f in pool if math.isfinite(f)]
        best = self._survivors[0][0].graph
        return {
            "population_mean": statistics.fmean(population) if population else math.nan,
            "population_median": statistics.median(population) if population else math.nan,
            "population_best": self._survivors[0][1],
            "temperature": temperature,
            "best_nodes": float(best.num_nodes),
            "best_edges": float(best.num_edges),
        }

    def _breed(self, temperature: float) -> list[OscillatorGraphController]:
        """``offspring_per_survivor`` mutated offspring of each survivor, best survivor first (§2.3)."""
        free = self.constraints.free_motors
        return [self._controller(mutate(parent.graph, self.rng, self.config, temperature, free))
                for parent, _ in self._survivors for _ in range(self.config.offspring_per_survivor)]
