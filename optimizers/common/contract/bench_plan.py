"""What a trainer offers ``humanoid-crawl bench``: the settings to time, the ratios to print between
them, and a timer of its own phases (:meth:`~optimizers.common.contract.plugin.Trainer.bench`).

The bench runs each available setting through the harness (``runner.run`` on the paper's problem,
seed 0, :attr:`BenchPlan.budget_seconds`), inside ``plan.timed_phases(timer)``, and prints three
rates a setting, in simulated seconds per wall second: of the whole run (start-up and the final
evaluation included), of its :data:`TRAINING_PHASE` phase alone, and *steady*: of that phase less what
its first :data:`UPDATE_PHASE` took more than the median of the others (compiling, warming up), which
is what a long run's simulated seconds cost. The bench never imports or patches a plugin: it
reads only what the plan says and what the timer is told.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from contextlib import AbstractContextManager
from dataclasses import dataclass
from typing import Any

PhaseTimer = Callable[[str, float], None]
"""``timer(phase, wall_seconds)``: called by a trainer's timed phases each time one ends."""

TRAINING_PHASE = "training"
"""The phase of a run that trains, once a run (PPO: ``model.learn``, its rollouts and updates):
the simulated seconds it charged, one evaluation's left out, over its wall seconds is the bench's
*training* rate."""
UPDATE_PHASE = "update"
"""One update of the policy, inside :data:`TRAINING_PHASE` (PPO: ``PPO.train``), once an update: the
first's excess over the median of the others is what *steady* leaves out. A run of fewer than
three updates has no excess."""


@dataclass(frozen=True)
class BenchSetting:
    """One setting of a trainer that the bench times."""

    options: Mapping[str, Any]
    """The trainer's options for the run (its ``Config`` fields). The run should evaluate once, at
    its end: the rates leave one evaluation's charge out of the trained simulated seconds."""
    every_env_in_a_worker: bool = False
    """Step every environment in a worker process, one worker a core (the harness's layout before
    :func:`~optimizers.common.running.runner.vec_env_layout`), instead of the harness's own layout."""
    available: bool = True
    """Whether it can run here (worked out when ``bench()`` is called; PPO: a compiled setting
    without a C++ compiler cannot). An unavailable setting is left out of the table."""
    optional: bool = False
    """A run of it that fails leaves it out of the table, with the error, instead of failing the
    bench."""
    missing_note: str = ""
    """Printed, in parentheses, below the ratios when the setting is not in the table."""


@dataclass(frozen=True)
class BenchRatio:
    """One line of the ratios below the table: the three rates of ``numerator`` over ``denominator``
    (both names of :attr:`BenchPlan.settings`), printed only when both are in the table."""

    label: str
    numerator: str
    denominator: str
    goal: str = ""
    """Printed after the ratios as it is (e.g. ``"   (goal >= 2)"``)."""


@dataclass(frozen=True)
class BenchPlan:
    """What the bench times of one trainer and how it prints it (its section of the bench)."""

    title: str
    """The section's heading, before ``", simulated s per wall s: ..."`` (PPO:
    ``"PPO training (rl-zoo3's hyperparameters; 1200 sim s a run)"``)."""
    settings: Mapping[str, BenchSetting]
    """The settings, by the name the table prints (at most 38 characters), in the table's order."""
    timed_phases: Callable[[PhaseTimer], AbstractContextManager[Any]]
    """``with plan.timed_phases(timer): ...``: inside the block, every run of the trainer calls
    ``timer(phase, wall_seconds)`` as each of its :data:`TRAINING_PHASE` and :data:`UPDATE_PHASE` phases ends;
    outside it, the trainer runs as it always does. A run that never reports :data:`TRAINING_PHASE` has
    no training rate: the bench fails."""
    reference: str
    """The setting compared with the raw physics of the GA trials, below the ratios (the defaults)."""
    reference_label: str
    """How that comparison's line names it (PPO: ``"PPO now"``)."""
    also_against_raw: Sequence[tuple[str, str]] = ()
    """Further settings compared with the raw physics, each ``(setting, label)`` (SAC: its compiled
    update beside SB3's), printed after the reference's line when they are in the table."""
    ratios: Sequence[BenchRatio] = ()
    budget_seconds: float = 1200.0
    """Simulated seconds of each timed run, start-up and the final evaluation included."""
    training: str = "its training phase"
    """What the *training* rate times, as the heading says it (PPO: ``"model.learn"``)."""
    steady: str = "warming up"
    """What the first update's excess is, as the heading says it (PPO: ``"the compiling"``)."""
    notes: Callable[[Mapping[str, tuple[float, float, float]]], Sequence[str]] | None = None
    """Lines printed at the end of the section, measured after its runs: ``notes(rates)``, with the
    three rates of each setting in the table (SAC: the arithmetic floor of one gradient step,
    :mod:`optimizers.sac.arithmetic`, and the rate it caps training at)."""

    def __post_init__(self) -> None:
        names = set(self.settings)
        unknown = sorted(({n for r in self.ratios for n in (r.numerator, r.denominator)}
                          | {setting for setting, _ in self.also_against_raw}) - names)
        if self.reference not in names or unknown:
            raise ValueError(f"a bench plan's reference and ratios name its settings; unknown: "
                             f"{sorted({self.reference} - names) + unknown}")
