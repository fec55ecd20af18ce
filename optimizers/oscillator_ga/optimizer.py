"""The paper's evolution (§2.3) with its variants (§2.4), as the ask/tell optimiser ``ga``.

"The evolution was always performed on populations of 100 controllers for 100 generations.
[...] The 20 survivors of each generation each went on to the next generation, along with
four mutated offspring each. There was no crossover mutation." (§2.3)

Generation 0 is ``population_size`` random graphs. After each :meth:`~OscillatorGA.tell`,
the survivors and the new controllers are ranked together by fitness (higher is better;
a tie goes to the one ranked or asked first, so survivors keep their place over offspring
of equal fitness; every fitness is finite, the base class checks), the best ``survivors`` are kept, and each gets
``offspring_per_survivor`` mutated offspring. The simulation is deterministic (the env is
bit-identical after every reset), so a survivor's fitness is already known: it is
remembered and never simulated again, and each later :meth:`~OscillatorGA.ask` returns only
the new offspring (80 with the defaults, instead of 100). The paper lost fitness at
generation 69 to a physics-engine fault (§3); a deterministic re-simulation cannot. On a
stochastic problem (varied worlds, §4) survivors are simulated again each generation, on
that generation's worlds (``reevaluate_survivors``).

With ``annealing`` (§2.4), the offspring of generation ``g`` are mutated at temperature
``initial_temperature x temperature_decay ** g`` (2.0 x 0.98^g: 2.0 for the first offspring,
about 0.27 by generation 99), which multiplies every mutation probability (capped at 1) and
magnitude; without it the temperature is 1. When the budget holds fewer than ``generations``
generations, ``anneal_to_budget`` (the default) fits the factor so that the last offspring the
run simulates are bred at the temperature of the full schedule's last ones (:func:`temperature_decay`,
:func:`generations_that_fit`, :meth:`OscillatorGA.run_info`, written to ``run.json``). The fit
counts every trial at its full length; a trial cut short by a blow-up costs less, so a run
with blow-ups may fit a generation more, and cool a little further, than planned.
"""

from __future__ import annotations

import math
import statistics
from typing import Any, ClassVar, Union

import numpy as np

from humanoid_crawl_env.action_layout import layout_for
from optimizers.common import (AskTellOptimizer, Budget, OptimizerConfig, OscillatorGraphController,
                               Problem, SensoryGraphController, config_from_dict, sensor_channels)

from .config import GAConfig
from .mutation import mutate, mutate_sensors, random_graph, random_sensors
from .presets import PRESET_FITNESS, PRESETS


def generations_that_fit(config: GAConfig, problem: Problem, budget: Budget | None) -> int:
    """How many of ``config.generations`` the budget pays for (all of them without a budget):
    generation 0 simulates the whole population, each later one the offspring (and the
    survivors again on a stochastic problem), each an evaluation of ``problem.evaluation_seconds``;
    the harness stops before a generation that would overspend."""
    if budget is None:
        return config.generations
    cost = problem.evaluation_seconds
    first = config.population_size * cost
    later = (config.population_size if problem.stochastic else config.population_size - config.survivors) * cost
    room = budget.sim_seconds + 1e-9 - first  # the harness's own tolerance (BudgetMeter.fits)
    if room < 0:
        return 1  # the harness refuses such a run before it starts
    return max(1, min(config.generations, 1 + math.floor(room / later)))


def temperature_decay(config: GAConfig, fitting: int) -> float:
    """The factor per generation when ``fitting`` generations fit (see ``anneal_to_budget``).

    The offspring simulated in generation g + 1 are bred at ``temperature(g)``, so the last
    ones a run simulates (in generation ``fitting - 1``) are bred at ``temperature(fitting -
    2)``; the factor makes that the temperature the full schedule's last offspring are bred at,
    ``initial x decay ** (generations - 2)`` (2.0 x 0.98^98, about 0.28). With fewer than 3
    generations there is at most one breeding, at the initial temperature."""
    if not config.anneal_to_budget or fitting >= config.generations or fitting < 3:
        return config.temperature_decay
    return config.temperature_decay ** ((config.generations - 2) / (fitting - 2))


Genome = Union[OscillatorGraphController, SensoryGraphController]
"""An open-loop graph, or with ``sensors`` a closed-loop one."""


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
    CONTROLLER_KINDS: ClassVar[tuple[str, ...]] = ("oscillator_graph", "sensory_oscillator_graph")
    SMOKE_OPTIONS: ClassVar[dict[str, Any]] = {"population_size": 4, "survivors": 2, "offspring_per_survivor": 1}
    """A population of 4 (2 survivors x (1 + 1)): generation 0 is 4 trials, each later one 2, so
    the ``smoke`` budget (120 sim s) holds two generations of 20 s trials."""

    def __init__(self, config: GAConfig | None, problem: Problem, seed: int, budget: Budget | None = None) -> None:
        config = GAConfig() if config is None else config
        super().__init__(config, problem, seed, budget)
        self.config: GAConfig = config
        self.constraints = config.constraints
        self.layout = layout_for(problem.env_kwargs)
        """What the graphs drive: the problem's body's outputs (20 motors, or 46 muscles)."""
        self.rng = np.random.default_rng(seed)
        self.channels = sensor_channels(problem.env_kwargs)
        """The sensor channels new sensor nodes may read (indices into ``SENSOR_CHANNELS``): the
        proprioceptive ones, and the contacts where the env has ``contact_sensors=True``."""
        self._survivors: list[tuple[Genome, float]] = []
        self._pending: list[Genome] = [self._random_genome() for _ in range(config.population_size)]
        self.decay = temperature_decay(config, generations_that_fit(config, problem, budget))
        """The annealing factor per generation: ``temperature_decay``, or fitted to the budget."""
        self.reevaluate_survivors = problem.stochastic
        """On a problem whose trials differ by seed (start noise, rough ground, ..., or K > 1
        scenarios), each generation meets new worlds, so a survivor's old fitness is one lucky or
        unlucky draw: survivors are simulated again beside their offspring, on the same
        scenarios, and ranked on the new fitness. On the paper's deterministic problem they never are."""

    @classmethod
    def preset(cls, name: str, **overrides: Any) -> GAConfig:
        """The config of preset ``name`` (see :mod:`.presets`), with ``overrides``."""
        if name not in cls.PRESETS:
            raise ValueError(f"unknown preset {name!r}; available: {sorted(cls.PRESETS)}")
        return config_from_dict(GAConfig, {**cls.PRESETS[name], **overrides})  # type: ignore[return-value]

    def _random_genome(self) -> Genome:
        free = self.constraints.free_outputs(self.layout)
        graph = random_graph(self.rng, self.config, free, self.layout)
        if not self.config.sensors:
            return OscillatorGraphController(graph, self.constraints)
        layer = random_sensors(self.rng, self.config, graph, free, self.channels)
        return SensoryGraphController(graph, layer, self.constraints)

    def _mutant(self, parent: Genome, temperature: float) -> Genome:
        free = self.constraints.free_outputs(parent.graph.layout)
        graph = mutate(parent.graph, self.rng, self.config, temperature, free)
        if not isinstance(parent, SensoryGraphController):
            return OscillatorGraphController(graph, self.constraints)
        layer = mutate_sensors(parent.sensors, graph, self.rng, self.config, temperature, free, self.channels)
        return SensoryGraphController(graph, layer, self.constraints)

    @classmethod
    def run_info(cls, config: GAConfig, problem: Problem, budget: Budget) -> dict[str, Any] | None:  # type: ignore[override]
        """With annealing, the schedule this run follows: how many generations fit the budget,
        the factor per generation, and the temperatures its first and its last simulated
        offspring are bred at (§2.4)."""
        if not config.annealing:
            return None
        fitting = generations_that_fit(config, problem, budget)
        decay = temperature_decay(config, fitting)
        return {"annealing": {
            "generations_that_fit": fitting,
            "temperature_decay": decay,
            "fitted_to_budget": decay != config.temperature_decay,
            "first_temperature": config.initial_temperature,
            "last_temperature": config.initial_temperature * decay ** max(fitting - 2, 0),
        }}

    def temperature(self, generation: int) -> float:
        """The temperature the offspring of ``generation``'s survivors are mutated at (§2.4)."""
        if not self.config.annealing:
            return 1.0
        return self.config.initial_temperature * self.decay ** generation

    @property
    def done(self) -> bool:
        """Whether all ``generations`` have been told."""
        return self.generation >= self.config.generations

    @property
    def survivors(self) -> list[tuple[Genome, float]]:
        """The current survivors and their remembered fitness, best first."""
        return list(self._survivors)

    @property
    def best_controller(self) -> Genome | None:
        return self._survivors[0][0] if self._survivors else None

    @property
    def best_fitness(self) -> float:
        return self._survivors[0][1] if self._survivors else -math.inf

    def _ask(self) -> list[Genome]:
        """The controllers to simulate next: every one in generation 0, then the new offspring
        (after the survivors, on a stochastic problem: see ``reevaluate_survivors``)."""
        if getattr(self, "reevaluate_survivors", False):
            return [c for c, _ in self._survivors] + list(self._pending)
        return list(self._pending)

    def _tell(self, controllers: list[Genome], fitness: list[float]) -> dict[str, float]:
        """Rank the asked controllers with the survivors, keep the best, breed the next offspring.

        Returns statistics of the whole population (survivors included) for the curve line:
        ``population_mean``, ``population_median``, ``population_best``, ``temperature`` (the
        one this generation's offspring are mutated at), ``best_nodes`` and ``best_edges``.
        """
        pending = self._pending
        values = [float(f) for f in fitness]
        ranked_values = [-math.inf if math.isnan(v) else v for v in values]

        if getattr(self, "reevaluate_survivors", False):  # the survivors first, on this generation's worlds
            n = len(self._survivors)
            pool = [(c, v) for (c, _), v in zip(self._survivors, ranked_values[:n])]
            pool += list(zip(pending, ranked_values[n:]))
        else:
            pool = self._survivors + list(zip(pending, ranked_values))
        order = sorted(range(len(pool)), key=lambda i: (-pool[i][1], i))  # ties: the earlier one first
        self._survivors = [pool[i] for i in order[: self.config.survivors]]

        temperature = self.temperature(self.generation)  # the base class counts this generation after _tell
        last = self.generation + 1 >= self.config.generations
        self._pending = [] if last else self._breed(temperature)

        population = [f for _, f in pool if math.isfinite(f)]
        best = self._survivors[0][0]
        statistics_ = {
            "population_mean": statistics.fmean(population) if population else math.nan,
            "population_median": statistics.median(population) if population else math.nan,
            "population_best": self._survivors[0][1],
            "temperature": temperature,
            "best_nodes": float(best.graph.num_nodes),
            "best_edges": float(best.graph.num_edges),
        }
        if isinstance(best, SensoryGraphController):
            statistics_ |= {"best_sensors": float(best.sensors.num_sensors),
                            "best_sensor_edges": float(best.sensors.num_edges)}
        return statistics_

    def _breed(self, temperature: float) -> list[Genome]:
        """``offspring_per_survivor`` mutated offspring of each survivor, best survivor first (§2.3)."""
        return [self._mutant(parent, temperature)
                for parent, _ in self._survivors for _ in range(self.config.offspring_per_survivor)]
