"""What ``humanoid-crawl bench`` times of PPO (:meth:`optimizers.ppo.PPOTrainer.bench`): six
settings through the harness, each change on the one before, and a timer of ``model.learn`` and of
each update."""

from __future__ import annotations

from contextlib import AbstractContextManager
from typing import Any

from stable_baselines3 import PPO

from optimizers.common import (TRAINING_PHASE, UPDATE_PHASE, BenchPlan, BenchRatio, BenchSetting, PhaseTimer,
                               timed_methods)
from optimizers.common import timed_calls  # noqa: F401 (experiments/ppo-speed imports it from here)

from .compiled_update import CompiledUpdatePPO, cpp_compiler

BUDGET_SECONDS = 1200.0
"""Simulated s of each timed PPO run, start-up included: 17 rollouts and updates with 2
environments, 4 with 8 (2,048 steps an environment each; at least 3, for the *steady* rate),
and one charged evaluation (20 s) at the end (``n_evaluations=1``, so that the rate is
training's, not evaluation's)."""

BEFORE = "PPO before: 2 envs, Adam loop"
NOW = "PPO now: 8 envs, 4 in the trainer"
COMPILED = "PPO, update compiled (compile_update)"
NATIVE = "PPO, compiled, native kernels"
COMPILED_SETTINGS = (COMPILED, NATIVE)
"""The settings that need a C++ compiler: left out where none is installed, or where it cannot build."""

SETTINGS: dict[str, tuple[dict[str, Any], bool]] = {
    BEFORE: ({"n_envs": 2, "fused_adam": False}, True),
    "PPO: 8 envs in 2 workers, Adam loop": ({"n_envs": 8, "fused_adam": False}, True),
    "PPO: 8 envs in 2 workers, fused Adam": ({"n_envs": 8, "fused_adam": True}, True),
    NOW: ({"n_envs": 8, "fused_adam": True}, False),
    COMPILED: ({"n_envs": 8, "fused_adam": False, "compile_update": True}, False),
    NATIVE: ({"n_envs": 8, "fused_adam": False, "compile_update": True, "compile_kernels": "native"}, False)}
"""The PPO runs timed, by name: ``(options, every environment in a worker)``, each change on the one
before: PPO's first defaults (2 environments, SB3's Adam loop, one worker an environment),
rl-zoo3's 8 environments (4 in each of 2 workers), fused Adam, the harness's own layout
(:func:`~optimizers.common.running.runner.vec_env_layout`: 4 stepped in the trainer's own process, 4 in one
worker), which is today's default, the preset ``ppo:compiled`` (``compile_update``,
:mod:`optimizers.ppo.compiled_update`), and the same with TorchInductor's own kernels
(``compile_kernels="native"``; the last two left out where no C++ compiler is installed). No setting
changes a result but the first two and the last two (tests/test_recorded_results.py)."""

RATIOS = (BenchRatio("PPO now / before", NOW, BEFORE, "   (goal >= 2)"),
          BenchRatio("8 envs / 2 envs, Adam loop", "PPO: 8 envs in 2 workers, Adam loop", BEFORE),
          BenchRatio("fused Adam / loop, 8 envs", "PPO: 8 envs in 2 workers, fused Adam",
                     "PPO: 8 envs in 2 workers, Adam loop"),
          BenchRatio("4 in the trainer / 2 workers", NOW, "PPO: 8 envs in 2 workers, fused Adam"),
          BenchRatio("update compiled / now", COMPILED, NOW),
          BenchRatio("update compiled / before", COMPILED, BEFORE, "   (goal >= 2)"),
          BenchRatio("native kernels / portable", NATIVE, COMPILED))
"""What the bench prints below its table: each change's gain, and the two goals."""


def timed_phases(timer: PhaseTimer) -> AbstractContextManager[None]:
    """Inside the block, every PPO model (SB3's and the compiled update's) reports each
    ``learn`` as :data:`~optimizers.common.contract.bench_plan.TRAINING_PHASE` and each ``train`` (an
    update) as :data:`~optimizers.common.contract.bench_plan.UPDATE_PHASE` to ``timer``; the methods are
    SB3's and this package's own again when it ends (:func:`optimizers.common.timed_methods`). Only the
    clock is read: no number changes."""
    return timed_methods(timer, {(PPO, "learn"): TRAINING_PHASE, (PPO, "train"): UPDATE_PHASE,
                                 (CompiledUpdatePPO, "train"): UPDATE_PHASE})


def plan() -> BenchPlan:
    """PPO's section of the bench: :data:`SETTINGS` on :data:`BUDGET_SECONDS` each, one evaluation
    at the end, the compiled ones available only where a C++ compiler is installed."""
    compiler = cpp_compiler() is not None
    settings = {name: BenchSetting(options={**options, "n_evaluations": 1}, every_env_in_a_worker=workers,
                                   available=compiler or name not in COMPILED_SETTINGS,
                                   optional=name in COMPILED_SETTINGS,
                                   missing_note="compile_update left out: no C++ compiler, or it failed; see above"
                                   if name == COMPILED else "")
                for name, (options, workers) in SETTINGS.items()}
    return BenchPlan(title=f"PPO training (rl-zoo3's hyperparameters; {BUDGET_SECONDS:g} sim s a run)",
                     settings=settings, timed_phases=timed_phases, reference=NOW, reference_label="PPO now",
                     ratios=RATIOS, budget_seconds=BUDGET_SECONDS, training="model.learn", steady="the compiling")
