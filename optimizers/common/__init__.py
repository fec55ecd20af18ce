"""The framework every optimiser plugs into; the plugins (``optimizers.oscillator_ga``,
``optimizers.cma_es``, ``optimizers.ppo``) import only what this package exports.

* the problem: :mod:`.problem` (Problem, Budget, EpisodeResult)
* controllers and their kinds: :mod:`.controllers`; families to reuse:
  :mod:`.oscillator_graph` (the paper's oscillator graphs, §2.2, with the §2.4 constraints of
  :mod:`.oscillator_constraints`; closed loop with the sensor nodes of §4:
  :mod:`.sensory_graph`, reading the channels of :mod:`.sensors`) and :mod:`.oscillator_bank` (a dense bank of harmonics as
  such a graph); ``best.json`` files: :mod:`.controller_files`
* the plugin contract: :mod:`.plugin` (AskTellOptimizer, Trainer, TrainingContext, configs,
  PluginError), and what a trainer offers the bench: :mod:`.bench_plan` (its phases timed:
  :mod:`.timed_methods`); optimisers by name: :mod:`.registry`;
  for a reinforcement-learning trainer: a policy's observation statistics :mod:`.observation_normalizer`,
  the policy as a controller :mod:`.policy_controller`
  and its plain files beside ``best.json`` :mod:`.policy_files`, an SB3 model trained within the
  budget :mod:`.sb3_budget`, its update's gradient step compiled :mod:`.compiled_step` (names that
  import torch, in
  :data:`LAZY_EXPORTS`, are imported on first use)
* where trials run: :mod:`.evaluation` (serial, process pool, Ray); a trainer's charged
  environments: :mod:`.charging`
* varied worlds: training scenarios :mod:`.scenarios`, the robustness suite :mod:`.robustness`,
  the cross-engine problem's evaluation and transfer both ways :mod:`.cross_engine`
* runs: :mod:`.runner`; comparisons and the final evaluation: :mod:`.comparison`; what they
  leave: :mod:`.records`, :mod:`.results`, :mod:`.report`; replays: :mod:`.replay`; reading the
  files of a folder a user may have been sent (regular files only, size limits, typed fields):
  :mod:`.run_files`
* the command line: :mod:`.cli`; speed: :mod:`.benchmark`
"""

import importlib
from typing import Any

from .contract.bench_plan import TRAINING_PHASE, UPDATE_PHASE, BenchPlan, BenchRatio, BenchSetting, PhaseTimer
from .contract.controllers import (Controller, JsonController, OpenLoopController, controller_kinds,
                                   register_controller_kind, rollout)
from .contract.observation_normalizer import ObservationNormalizer
from .contract.policy_controller import PolicyController
from .contract.plugin import (CHECKPOINT_FILES, RESERVED_STATISTICS, AskTellOptimizer, BudgetSpent, OptimizerConfig,
                              PluginError, Trainer, TrainingContext, config_from_dict)
from .contract.problem import BUDGET_PRESETS, FITNESSES, Budget, EpisodeResult, Problem
from .contract.registry import available, get, register
from .contract.timed_methods import timed_calls, timed_methods
from .graphs.controller_files import load_controller, save_controller
from .graphs.oscillator_bank import OscillatorBank
from .graphs.oscillator_constraints import SYMMETRIES, Constraints
from .graphs.oscillator_graph import OscillatorGraph, OscillatorGraphController
from .graphs.sensors import CHANNELS as SENSOR_CHANNELS, sensor_channels
from .graphs.sensory_graph import SensorLayer, SensoryGraphController
from .running.comparison import compare, final_evaluation, summarize
from .running.runner import RunFailed, load_curve, run
from .storage.records import Comparison, RunResult
from .storage.run_files import CHECKPOINT_NPZ_LIMIT, RunFileError, check_npz, check_torch_archive, exists, is_regular

__all__ = [
    "AskTellOptimizer", "BUDGET_PRESETS", "CHECKPOINT_FILES", "CHECKPOINT_NPZ_LIMIT", "BenchPlan", "BenchRatio", "BenchSetting", "Budget", "BudgetSpent",
    "Comparison", "Constraints", "Controller", "PhaseTimer", "TRAINING_PHASE", "UPDATE_PHASE",
    "EpisodeResult", "FITNESSES", "JsonController", "ObservationNormalizer", "OpenLoopController", "OptimizerConfig", "OscillatorBank",
    "OscillatorGraph", "OscillatorGraphController", "PluginError", "PolicyController", "Problem", "RESERVED_STATISTICS", "RunFailed",
    "RunFileError", "RunResult", "SENSOR_CHANNELS", "SYMMETRIES", "SensorLayer", "SensoryGraphController", "Trainer", "TrainingContext", "available",
    "check_npz", "check_torch_archive", "compare", "config_from_dict", "exists", "is_regular", "controller_kinds", "final_evaluation", "get", "load_controller", "load_curve", "register",
    "register_controller_kind", "rollout", "run", "save_controller", "sensor_channels", "summarize",
    "timed_calls", "timed_methods", "file_beside", "load_policy", "normalization_files", "weights_file",
    "BudgetCallback", "check_one_step_fits", "fits_in_budget", "timesteps_left", "vector_step_seconds",
    "KERNELS", "PORTABLE_KERNELS", "adam_state", "adam_step", "compile_step", "cpp_compiler", "kernel_options",
    "require_cpp_compiler",
]

LAZY_EXPORTS: dict[str, str] = {
    "file_beside": "contract.policy_files", "load_policy": "contract.policy_files",
    "normalization_files": "contract.policy_files", "weights_file": "contract.policy_files",
    **dict.fromkeys(("BudgetCallback", "check_one_step_fits", "fits_in_budget", "timesteps_left",
                     "vector_step_seconds"), "contract.sb3_budget"),
    **dict.fromkeys(("KERNELS", "PORTABLE_KERNELS", "adam_state", "adam_step", "compile_step", "cpp_compiler",
                     "kernel_options", "require_cpp_compiler"), "contract.compiled_step"),
}
"""The exports that import torch (or stable-baselines3), each by the module of this package that
holds it: imported when first used (PEP 562's module ``__getattr__``; ``from optimizers.common import
load_policy`` works as for any name), so that ``import optimizers.common`` imports no torch and the
command line and the GA's and CMA-ES's worker processes start without it."""


def __getattr__(name: str) -> Any:
    if name not in LAZY_EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{LAZY_EXPORTS[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(LAZY_EXPORTS))


from .contract import moved

moved.install()
