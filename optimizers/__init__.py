"""Optimisers that search for HumanoidCrawl-v0 controllers, and the harness that compares them.

* the plugin API: :mod:`optimizers.api` (Problem, Budget, controllers, AskTellOptimizer, Trainer)
* optimisers by name: :mod:`optimizers.registry` (built-ins ``ga``, ``cma``, ``ppo``; entry-point
  group ``humanoid_crawl.optimizers`` for third-party ones)
* where trials run: :mod:`optimizers.evaluation` (serial, process pool, Ray)
* runs and comparisons: :mod:`optimizers.harness`; the command line: :mod:`optimizers.cli`
"""

from .api import (AskTellOptimizer, Budget, Controller, EpisodeResult, OpenLoopController, OptimizerConfig,
                  Problem, Trainer, TrainingContext, load_controller, rollout, save_controller)
from .harness import compare, run
from .registry import available, get, register

__all__ = [
    "AskTellOptimizer", "Budget", "Controller", "EpisodeResult", "OpenLoopController", "OptimizerConfig",
    "Problem", "Trainer", "TrainingContext", "available", "compare", "get", "load_controller", "register",
    "rollout", "run", "save_controller",
]
