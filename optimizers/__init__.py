"""Optimisers that search for HumanoidCrawl-v0 controllers, and the framework that compares them.

* the framework: :mod:`optimizers.common` (problem, controllers, the plugin contract,
  registry, evaluators, runs, comparisons, reports, the command line); its public names are
  re-exported here
* the plugins, which import only that public API: :mod:`optimizers.oscillator_ga` (``ga``,
  the paper's GA), :mod:`optimizers.cma_es` (``cma``), :mod:`optimizers.ppo` (``ppo``); and
  third-party ones through the entry-point group ``humanoid_crawl.optimizers``
"""

from typing import Any

from . import common as _common
from .common import __all__  # noqa: F401
from .common.contract import registry  # noqa: F401  (the registry module, as the attribute optimizers.registry)

globals().update({name: getattr(_common, name) for name in __all__ if name not in _common.LAZY_EXPORTS})


def __getattr__(name: str) -> Any:
    """The names of ``optimizers.common.LAZY_EXPORTS`` (they import torch), when first used."""
    if name in _common.LAZY_EXPORTS:
        return getattr(_common, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_common.LAZY_EXPORTS))
