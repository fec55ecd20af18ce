"""Evolving a gait library: one gait per command, later gaits from the states earlier ones produce.

Issue 48, item 2, and the question of the paper's §1: "where do we get these periodic
movements?" Each command's gait is evolved by an ask/tell optimiser (the GA of §2.2-2.4 by
default, with integral frequencies on a 1 Hz base so every gait shares one cycle) on that
command's directed objective (:mod:`humanoid_crawl_env.directed`):

* the **first** gait from the standing start, as the paper's trials: it plays from t = 0 and is
  scored from ``START_SECONDS`` (2 s, §2.4) for ``gait_cycles`` cycles;
* every **later** gait from the states the gaits before it produce: each candidate is tried once
  after each earlier gait, that gait playing from the standing start for 2 s and
  ``lead_cycles`` cycles, the candidate switched in on that cycle boundary and scored from the
  switch, in the body's frame there, for ``gait_cycles`` cycles (:class:`~.lead_in.LeadIn`); its
  fitness is the mean over the earlier gaits. So a turn gait is selected for turning out of a
  walk, not only out of a standing start.

Every trial is charged whole (lead included: it is simulated), and each gait's evolution spends
at most ``budget`` simulated seconds (at least one generation). The energy a trial's directed
objective divides by is the env's, from reset, so a later gait's includes the lead's: the same
for every candidate of one lead (a deterministic trial), it acts as a larger ``k`` and leaves the
ranking one of progress.

Then every gait is measured (:func:`~.cycles.measure_cycles`) in the motion it was evolved for,
``measure_cycles`` cycles of its velocity, yaw rate and energy in the body's frame: the first gait
from the standing start after 2 s, a later gait after the switch from the first gait it was
evolved from, once ``switch_cycles`` cycles have settled it (``measured_after``). And every switch
from one gait to another: the progress the new gait makes in its first ``switch_cycles`` cycles
after the switch against its steady progress per cycle (``retained``, 1.0 = switching costs
nothing).

An evolution may keep its state after every generation in an :class:`EvolutionState` (a
:class:`~.checkpoint.LibraryCheckpoint`, as ``library evolve`` keeps beside its ``--out``) and go
on from it after an interruption: with the same code, the library is the same bit for bit,
interrupted or not.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from optimizers.common import (AskTellOptimizer, Budget, OpenLoopController, OptimizerConfig, Problem,
                               config_from_dict)
from optimizers.common.contract import registry
from optimizers.common.trials.evaluation import make_evaluator
from optimizers.common.trials.scenarios import MAX_RUN_SEED

from .cycles import CYCLE_SECONDS, Cycle, measure_cycles
from .lead_in import LeadIn
from .library_file import LIBRARY_KINDS, Gait, GaitLibrary, check_torque_body, commands_of

DEFAULT_COMMANDS = ("forwards", "backwards", "turn_left", "turn_right")
"""The commands a library holds by default: the paper's §1 list, forwards, turn, backwards, with
both turns."""
START_SECONDS = 2.0
"""s, when a standing-start trial is first scored (the env's ``start_time``, §2.4)."""
GA_DEFAULTS: dict[str, Any] = {"annealing": True, "integral_frequencies": True, "frequency_base_hz": CYCLE_SECONDS}
"""The GA's options for a library: the ``integral`` preset's (§2.4, the paper's best), on a 1 Hz base."""


@dataclass(frozen=True)
class LibrarySettings:
    """How a library is evolved and measured."""

    commands: tuple[str, ...] = DEFAULT_COMMANDS
    """The gaits to evolve, in order (later ones start from the states of earlier ones)."""
    optimizer: str = "ga"
    """Any registered ask/tell optimiser whose controllers are ``oscillator_graph`` and repeat every cycle."""
    options: Mapping[str, Any] = field(default_factory=dict)
    """The optimiser's options, over :data:`GA_DEFAULTS` for the GA (and its ``SMOKE_OPTIONS`` on ``smoke``)."""
    budget: Budget = Budget(30_000.0, "quick")
    """Simulated seconds each gait's evolution may spend: it stops before the first generation that
    would go past them, except that the first generation always runs whole (so a budget below one
    generation's trials, such as ``smoke``'s for a later gait, is exceeded by that generation)."""
    gait_cycles: int = 8
    """Cycles a candidate is scored over (8 s: long enough that a start-up lurch does not win)."""
    lead_cycles: int = 4
    """Cycles an earlier gait plays after the 2 s start before a later gait is switched in."""
    measure_cycles: int = 6
    """Cycles each gait is measured over from the standing start."""
    switch_cycles: int = 2
    """Cycles after a switch over which its cost is measured."""
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    """The world (``HumanoidCrawl-v0``'s keywords, ``engine`` among them)."""
    seed: int = 0
    evaluator: str = "serial"
    workers: int | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "commands", tuple(commands_of(self.commands)))
        for name in ("gait_cycles", "lead_cycles", "measure_cycles", "switch_cycles"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 600:
                raise ValueError(f"{name} must be an integer in 1..600 (cycles of {CYCLE_SECONDS:g} s); got {value!r}")
        if "start_time" in self.env_kwargs:
            raise ValueError("env_kwargs may not set start_time: a library sets it per trial (2 s, or the switch)")
        check_torque_body(self.env_kwargs)


@dataclass
class GaitSearch:
    """The live state of one gait's evolution, between two generations."""

    optimizer: AskTellOptimizer
    spent: float = 0.0
    """Simulated seconds this gait's evolution has spent."""
    best: OpenLoopController | None = None
    best_fitness: float = -math.inf


class EvolutionState(Protocol):
    """Where an evolution keeps its state and goes on from (:class:`~.checkpoint.LibraryCheckpoint`)."""

    path: Path
    gaits: list[Gait]
    search: GaitSearch | None
    wall_seconds: float

    @property
    def resumed(self) -> bool: ...

    def save(self, gaits: list[Gait], search: GaitSearch | None, wall_seconds: float) -> None: ...


def _problem(settings: LibrarySettings, command: str, lead_seconds: float) -> Problem:
    return Problem(env_kwargs={**settings.env_kwargs, "start_time": lead_seconds},
                   episode_seconds=lead_seconds + settings.gait_cycles * CYCLE_SECONDS, fitness=command)


def _check_gait(controller: Any, optimizer: str) -> None:
    """A candidate must be a library kind and repeat every cycle (one line naming what it is not)."""
    if getattr(controller, "kind", None) not in LIBRARY_KINDS:
        raise ValueError(f"optimizer {optimizer!r} asks {type(controller).__name__} controllers; a library holds "
                         f"{', '.join(LIBRARY_KINDS)}")
    times = np.linspace(0.0, CYCLE_SECONDS, 7)
    if not np.allclose(controller.actions(times), controller.actions(times + CYCLE_SECONDS), atol=1e-9):
        raise ValueError(f"optimizer {optimizer!r} asks gaits that do not repeat every {CYCLE_SECONDS:g} s: give it "
                         f"integral frequencies on a {CYCLE_SECONDS:g} Hz base (the GA's integral_frequencies)")


def evolve_gait(settings: LibrarySettings, command: str, leads: Sequence[OpenLoopController], evaluator: Any,
                seed: int, progress: Callable[[str], None] | None = None, search: GaitSearch | None = None,
                on_generation: Callable[[GaitSearch], None] | None = None) -> tuple[OpenLoopController, float, float]:
    """The best gait for ``command`` an optimiser finds within ``settings.budget``, scored from the
    standing start (no ``leads``) or from each of ``leads``' states; returns it, its fitness and
    the simulated seconds spent. ``search``: the state a checkpoint kept, to go on from (else a
    new optimiser of ``seed``); ``on_generation`` is given the state after every ``tell``."""
    lead_seconds = START_SECONDS + (settings.lead_cycles * CYCLE_SECONDS if leads else 0.0)
    problem = _problem(settings, command, lead_seconds)
    scenarios = max(1, len(leads))
    if search is None:
        search = GaitSearch(_optimizer(settings, problem, seed, scenarios))
    optimizer = search.optimizer
    while not optimizer.done:
        batch = optimizer.ask()
        cost = len(batch) * scenarios * problem.episode_seconds
        if search.spent > 0 and search.spent + cost > settings.budget.sim_seconds:
            break
        for c in batch:
            _check_gait(c, settings.optimizer)
        trials = [(LeadIn(lead, lead_seconds, c) if leads else c, problem, 0) for c in batch for lead in (leads or [None])]
        results = evaluator.evaluate_trials(trials)
        fitness = [statistics.fmean(r.fitness for r in results[i * scenarios:(i + 1) * scenarios])
                   for i in range(len(batch))]
        optimizer.tell(batch, fitness)
        search.spent += cost
        top = max(range(len(batch)), key=lambda i: (fitness[i], -i))
        if fitness[top] > search.best_fitness:
            search.best, search.best_fitness = batch[top], fitness[top]
        if on_generation is not None:
            on_generation(search)
        if progress is not None:
            progress(f"{command}: generation {optimizer.generation}, best {search.best_fitness:.3g}, "
                     f"{search.spent:,.0f} of {settings.budget.sim_seconds:,.0f} sim s")
    assert search.best is not None
    return search.best, search.best_fitness, search.spent


def optimizer_config(settings: LibrarySettings) -> tuple[type[AskTellOptimizer], OptimizerConfig]:
    """The optimiser class and the whole configuration every gait of a library is evolved with:
    :data:`GA_DEFAULTS` for the GA, its ``SMOKE_OPTIONS`` on ``smoke``, then ``settings.options``."""
    cls = registry.get(settings.optimizer)
    if not issubclass(cls, AskTellOptimizer):
        raise ValueError(f"optimizer {settings.optimizer!r} is not an ask/tell optimiser; a library evolves with one "
                         f"(ga, cma, ...)")
    defaults = GA_DEFAULTS if settings.optimizer == "ga" else {}
    smoke = dict(cls.SMOKE_OPTIONS) if settings.budget.smoke else {}
    return cls, config_from_dict(cls.Config, {**defaults, **smoke, **dict(settings.options)})


def _optimizer(settings: LibrarySettings, problem: Problem, seed: int, scenarios: int) -> AskTellOptimizer:
    cls, config = optimizer_config(settings)
    return cls(config, problem, seed, Budget(settings.budget.sim_seconds / scenarios))


def _cycles(cycles: list[Cycle]) -> list[dict[str, float]]:
    return [{"forward": c.forward, "left": c.left, "yaw": c.yaw, "energy": c.energy} for c in cycles]


def measure_library(library: GaitLibrary, settings: LibrarySettings) -> float:
    """Measure every gait's cycles from the standing start and every switch between two gaits
    (module docstring), into ``library``; returns the simulated seconds it took."""
    env_kwargs, spent = dict(settings.env_kwargs), 0.0
    steady: dict[str, float] = {}
    lead_seconds = START_SECONDS + settings.lead_cycles * CYCLE_SECONDS
    commands = set(library.commands)
    for gait in library.gaits:
        after = next((c for c in gait.evolved_from if c in commands and c != gait.command), None)
        if after is None:  # evolved from the standing start (or its leads are not in this library)
            controller, start = gait.controller, START_SECONDS
        else:
            controller = LeadIn(library.gait(after).controller, lead_seconds, gait.controller)
            start = lead_seconds + settings.switch_cycles * CYCLE_SECONDS
        cycles, _ = measure_cycles(controller, start, settings.measure_cycles, env_kwargs)
        gait.cycles, gait.measured_after = _cycles(cycles), after or "standing"
        steady[gait.command] = statistics.fmean(c.progress(gait.command) for c in cycles) if cycles else 0.0
        spent += start + settings.measure_cycles * CYCLE_SECONDS
    library.switching = []
    for a in library.gaits:
        for b in library.gaits:
            if a is b:
                continue
            cycles, diverged = measure_cycles(LeadIn(a.controller, lead_seconds, b.controller), lead_seconds,
                                              settings.switch_cycles, env_kwargs)
            switched = statistics.fmean(c.progress(b.command) for c in cycles) if cycles else 0.0
            library.switching.append({
                "from": a.command, "to": b.command, "progress_per_cycle": switched,
                "steady_progress_per_cycle": steady[b.command],
                "retained": switched / steady[b.command] if steady[b.command] > 0 else None,
                "diverged": diverged})
            spent += lead_seconds + settings.switch_cycles * CYCLE_SECONDS
    return spent


def gait_seed(seed: int, index: int) -> int:
    """The optimiser's seed for a library's ``index``-th gait: a draw of NumPy's
    ``SeedSequence([seed, index])``, so that no gait of one library starts from the population
    and random stream of another library's gait (``seed + index`` gave library 1's first gait
    library 0's second gait's start), and libraries of different seeds are independent samples;
    within the harness's run seeds (0 to ``MAX_RUN_SEED``), as every training seed is, so that no
    seed an optimiser derives from it reaches the held-out ranges."""
    return int(np.random.SeedSequence([seed, index]).generate_state(1, np.uint64)[0] % (MAX_RUN_SEED + 1))


def evolve_library(settings: LibrarySettings, progress: Callable[[str], None] | None = None,
                   checkpoint: EvolutionState | None = None) -> GaitLibrary:
    """One gait per command of ``settings`` (module docstring), measured; deterministic for a seed.
    ``checkpoint``: go on from its state, and keep the state in it after every generation
    (:mod:`.checkpoint`); with the same code the library is the same, interrupted or not."""
    first = _problem(settings, settings.commands[0], START_SECONDS)
    first.check()
    gaits: list[Gait] = list(checkpoint.gaits) if checkpoint is not None else []
    search = checkpoint.search if checkpoint is not None else None
    started = time.perf_counter() - (checkpoint.wall_seconds if checkpoint is not None else 0.0)

    def save(state: GaitSearch | None) -> None:
        if checkpoint is not None:
            checkpoint.save(gaits, state, time.perf_counter() - started)

    if progress is not None and checkpoint is not None and checkpoint.resumed:
        where = f"generation {search.optimizer.generation} of " if search is not None else "the start of "
        progress(f"resuming from {checkpoint.path}: {len(gaits)} gait(s) done, at {where}"
                 f"{settings.commands[len(gaits)] if len(gaits) < len(settings.commands) else 'the measurement'}")
    with make_evaluator(settings.evaluator, first, settings.workers) as evaluator:
        for i in range(len(gaits), len(settings.commands)):
            command, leads = settings.commands[i], [g.controller for g in gaits]
            controller, fitness, spent = evolve_gait(settings, command, leads, evaluator, gait_seed(settings.seed, i),
                                                     progress, search, on_generation=save)
            search = None
            gaits.append(Gait(command, controller, [g.command for g in gaits] or ["standing"], fitness, spent))
            save(None)
    library = GaitLibrary(gaits, dict(settings.env_kwargs), CYCLE_SECONDS,
                          {"name": settings.optimizer, "options": dict(settings.options)}, settings.seed)
    measurement = measure_library(library, settings)
    library.budget_sim_seconds = {"evolution": sum(g.budget_sim_seconds for g in gaits), "measurement": measurement}
    if checkpoint is not None:  # the whole wall time, every session's and the measurement's (not saved: it is done)
        checkpoint.wall_seconds = time.perf_counter() - started
    return library
