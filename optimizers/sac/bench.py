"""What ``humanoid-crawl bench`` times of SAC (:meth:`optimizers.sac.SACTrainer.bench`): SB3's SAC,
the compiled update, and the compiled update on four environments a step, side by side, at
rl-zoo3's update-to-data ratio, through the harness; a timer of ``model.learn`` and of each update
(``SAC.train``); and, below them, the arithmetic floor of one gradient step
(:mod:`optimizers.sac.arithmetic`) with the rate it caps training at."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from contextlib import AbstractContextManager

from stable_baselines3 import SAC

from optimizers.common import (TRAINING_PHASE, UPDATE_PHASE, BenchPlan, BenchRatio, BenchSetting, PhaseTimer,
                               Problem, timed_methods)

from . import arithmetic
from .compiled_update import CompiledUpdateSAC, cpp_compiler
from .config import SACConfig

BUDGET_SECONDS = 300.0
"""Simulated s of each timed SAC run: 18,000 steps at 60 Hz, the first 1,000 of them rl-zoo3's
random warm-up, then one gradient step each, and the final evaluation (20 s). At the 1.73
simulated s per wall s issue 47 measured of SB3's SAC, about 3 minutes a run."""

SB3 = "SAC, SB3's update"
COMPILED = "SAC, update compiled (compile_update)"
FOUR_ENVS = "SAC compiled, 4 envs, 4 gradient steps"

SETTINGS = {SB3: {}, COMPILED: {"compile_update": True},
            FOUR_ENVS: {"compile_update": True, "n_envs": 4, "gradient_steps": 4}}
"""The SAC runs timed, by name: its defaults (rl-zoo3's settings, one environment in the trainer's
process, one gradient step a step); the same with the compiled update
(:mod:`optimizers.sac.compiled_update`); and the compiled update stepping four environments at once
(the harness's worker processes, one policy call for the four) with four gradient steps a vector
step, so the same one gradient step a transition. Both compiled ones are left out where no C++
compiler is installed."""

RATIOS = (BenchRatio("update compiled / SB3's", COMPILED, SB3, "   (goal >= 4)"),
          BenchRatio("4 envs compiled / SB3's", FOUR_ENVS, SB3, "   (goal >= 4)"))
"""Issue 47's goal: at least 4 times SB3's SAC, in simulated s per wall s, at the same
update-to-data ratio."""


def floor_notes(rates: Mapping[str, tuple[float, float, float]],
                seconds: float | None = None) -> Sequence[str]:
    """The lines below SAC's section: the matrix products of one gradient step at the default
    settings (:func:`optimizers.sac.arithmetic.gradient_step_products`), timed alone (or taking
    ``seconds``), and the training rate they cap a timed run at when nothing else costs
    (:func:`~optimizers.sac.arithmetic.rate_ceiling`, over the run's trained steps, rl-zoo3's
    1,000 random ones without updates among them), beside SB3's steady rate."""
    import gymnasium as gym

    problem, config = Problem(), SACConfig()
    env = gym.make(problem.env_id, **problem.env_kwargs)
    try:
        observation_dim, action_dim = env.observation_space.shape[0], env.action_space.shape[0]
    finally:
        env.close()
    products = arithmetic.gradient_step_products(observation_dim, action_dim, config.net_arch, config.batch_size)
    if seconds is None:
        seconds = arithmetic.products_seconds(products)
    trained_steps = round((BUDGET_SECONDS - problem.evaluation_seconds) * problem.control_hz)
    ceiling = arithmetic.rate_ceiling(seconds, problem.control_hz,
                                      arithmetic.updates_per_step(trained_steps, config.learning_starts))
    lines = [f"a gradient step's matrix products alone ({len(products)} torch.mm, "
             f"{arithmetic.multiply_adds(products) / 1e6:.1f} M multiply-adds, float32, one thread): "
             f"{seconds * 1e3:.2f} ms, {2 * arithmetic.multiply_adds(products) / seconds / 1e9:.0f} GFLOP/s",
             f"  {'their ceiling, sim s per wall s':36s} {ceiling:10.1f}   (one gradient step a step after "
             f"the {config.learning_starts} random ones, {problem.control_hz} Hz, nothing else costing)"]
    if SB3 in rates:
        label = "ceiling / SB3's SAC steady"
        lines.append(f"  {label:36s} {ceiling / rates[SB3][2]:10.3f}   "
                     f"(what a faster update of these products can give at this ratio, at most)")
    return lines


def timed_phases(timer: PhaseTimer) -> AbstractContextManager[None]:
    """Inside the block, every SAC model (SB3's and the compiled update's) reports each ``learn`` as
    :data:`~optimizers.common.contract.bench_plan.TRAINING_PHASE` and each ``train`` (an update) as
    :data:`~optimizers.common.contract.bench_plan.UPDATE_PHASE`; SB3's and this package's methods again when
    it ends (:func:`optimizers.common.timed_methods`). Only the clock is read: no number changes."""
    return timed_methods(timer, {(SAC, "learn"): TRAINING_PHASE, (SAC, "train"): UPDATE_PHASE,
                                 (CompiledUpdateSAC, "train"): UPDATE_PHASE})


def plan() -> BenchPlan:
    """SAC's section of the bench: :data:`SETTINGS` on :data:`BUDGET_SECONDS` each, one evaluation at
    the end, each compared with the raw physics; the compiled ones only where a C++ compiler is; the
    arithmetic floor below (:func:`floor_notes`)."""
    compiler = cpp_compiler() is not None
    settings = {name: BenchSetting(options={**options, "n_evaluations": 1},
                                   available=compiler or name == SB3, optional=name != SB3,
                                   missing_note="compile_update left out: no C++ compiler, or it failed; see above"
                                   if name != SB3 else "")
                for name, options in SETTINGS.items()}
    return BenchPlan(title=f"SAC training (rl-zoo3's hyperparameters; {BUDGET_SECONDS:g} sim s a run)",
                     settings=settings, timed_phases=timed_phases, reference=SB3, reference_label="SB3's SAC",
                     also_against_raw=((COMPILED, "SAC compiled"), (FOUR_ENVS, "SAC 4 envs")),
                     ratios=RATIOS, notes=floor_notes, budget_seconds=BUDGET_SECONDS,
                     training="model.learn", steady="the compiling")
