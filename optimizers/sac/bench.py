"""What ``humanoid-crawl bench`` times of SAC (:meth:`optimizers.sac.SACTrainer.bench`): SB3's SAC
and the compiled update side by side, at rl-zoo3's update-to-data ratio, through the harness, and a
timer of ``model.learn`` and of each update (``SAC.train``)."""

from __future__ import annotations

from contextlib import AbstractContextManager

from stable_baselines3 import SAC

from optimizers.common import (TRAINING_PHASE, UPDATE_PHASE, BenchPlan, BenchRatio, BenchSetting, PhaseTimer,
                               timed_methods)

from .compiled_update import CompiledUpdateSAC, cpp_compiler

BUDGET_SECONDS = 300.0
"""Simulated s of each timed SAC run: 18,000 steps at 60 Hz, the first 1,000 of them rl-zoo3's
random warm-up, then one gradient step each, and the final evaluation (20 s). At the 1.73
simulated s per wall s issue 47 measured of SB3's SAC, about 3 minutes a run."""

SB3 = "SAC, SB3's update"
COMPILED = "SAC, update compiled (compile_update)"

SETTINGS = {SB3: {}, COMPILED: {"compile_update": True}}
"""The SAC runs timed, by name: its defaults (rl-zoo3's settings, one environment in the trainer's
process, one gradient step a step), and the same with the compiled update
(:mod:`optimizers.sac.compiled_update`; left out where no C++ compiler is installed)."""

RATIOS = (BenchRatio("update compiled / SB3's", COMPILED, SB3, "   (goal >= 4)"),)
"""Issue 47's goal: the compiled update at least 4 times SB3's SAC, in simulated s per wall s, at the
same update-to-data ratio."""


def timed_phases(timer: PhaseTimer) -> AbstractContextManager[None]:
    """Inside the block, every SAC model (SB3's and the compiled update's) reports each ``learn`` as
    :data:`~optimizers.common.contract.bench_plan.TRAINING_PHASE` and each ``train`` (an update) as
    :data:`~optimizers.common.contract.bench_plan.UPDATE_PHASE`; SB3's and this package's methods again when
    it ends (:func:`optimizers.common.timed_methods`). Only the clock is read: no number changes."""
    return timed_methods(timer, {(SAC, "learn"): TRAINING_PHASE, (SAC, "train"): UPDATE_PHASE,
                                 (CompiledUpdateSAC, "train"): UPDATE_PHASE})


def plan() -> BenchPlan:
    """SAC's section of the bench: :data:`SETTINGS` on :data:`BUDGET_SECONDS` each, one evaluation at
    the end, both compared with the raw physics; the compiled one only where a C++ compiler is."""
    compiler = cpp_compiler() is not None
    settings = {name: BenchSetting(options={**options, "n_evaluations": 1},
                                   available=compiler or name != COMPILED, optional=name == COMPILED,
                                   missing_note="compile_update left out: no C++ compiler, or it failed; see above"
                                   if name == COMPILED else "")
                for name, options in SETTINGS.items()}
    return BenchPlan(title=f"SAC training (rl-zoo3's hyperparameters; {BUDGET_SECONDS:g} sim s a run)",
                     settings=settings, timed_phases=timed_phases, reference=SB3, reference_label="SB3's SAC",
                     also_against_raw=((COMPILED, "SAC compiled"),), ratios=RATIOS, budget_seconds=BUDGET_SECONDS,
                     training="model.learn", steady="the compiling")
