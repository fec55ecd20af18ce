"""Optimisers by short name: the built-in ones, ones registered in code, and third-party
plugins found through the entry-point group ``humanoid_crawl.optimizers``.

A third-party package declares, in its ``pyproject.toml``::

    [project.entry-points."humanoid_crawl.optimizers"]
    my_search = "my_package.module:MySearch"

and ``humanoid-crawl run my_search`` finds it. Entry points are loaded only when named
(or when ``list`` shows every description).
"""

from __future__ import annotations

import importlib
from importlib.metadata import entry_points
from typing import Union

from .api import AskTellOptimizer, Trainer

ENTRY_POINT_GROUP = "humanoid_crawl.optimizers"
OptimizerClass = Union[type[AskTellOptimizer], type[Trainer]]

BUILTIN: dict[str, str] = {
    "ga": "optimizers.oscillator_ga:OscillatorGA",
    "cma": "optimizers.cma_es:CMAES",
    "ppo": "optimizers.ppo:PPOTrainer",
}
"""Built-in optimisers, as import paths so that naming one imports only it."""

_registered: dict[str, OptimizerClass] = {}


def register(name: str):
    """Class decorator registering an optimiser under ``name``; a name already taken is an error."""

    def decorate(cls: OptimizerClass) -> OptimizerClass:
        if not (isinstance(cls, type) and issubclass(cls, (AskTellOptimizer, Trainer))):
            raise TypeError(f"{cls!r} is neither an AskTellOptimizer nor a Trainer")
        taken_by = _registered.get(name)
        source = _sources().get(name)
        if (taken_by is not None and taken_by is not cls) or (taken_by is None and source not in (None, _path(cls))):
            raise ValueError(f"optimizer name {name!r} is already taken by "
                             f"{_path(taken_by) if taken_by else source}")
        cls.name = name
        _registered[name] = cls
        return cls

    return decorate


def _path(cls: type) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


def _sources() -> dict[str, str]:
    """Every known name and where it comes from; two sources for one name is an error."""
    sources = dict(BUILTIN)
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name in sources and sources[ep.name] != ep.value:
            raise ValueError(f"optimizer name {ep.name!r} is claimed twice: by {sources[ep.name]} and by "
                             f"{ep.value} (entry point of {ep.dist.name if ep.dist else 'an unknown package'})")
        sources[ep.name] = ep.value
    return sources


def available() -> list[str]:
    """All optimiser names, sorted."""
    return sorted(set(_sources()) | set(_registered))


def get(name: str) -> OptimizerClass:
    """The optimiser class called ``name``; importing only its module."""
    if name in _registered:
        return _registered[name]
    sources = _sources()
    if name not in sources:
        raise ValueError(f"unknown optimizer {name!r}; available: {', '.join(available())}")
    module, _, attr = sources[name].partition(":")
    cls = getattr(importlib.import_module(module), attr, None)
    if cls is None:
        raise ImportError(f"optimizer {name!r}: {module} has no {attr!r}")
    if not (isinstance(cls, type) and issubclass(cls, (AskTellOptimizer, Trainer))):
        raise TypeError(f"{sources[name]} (optimizer {name!r}) is neither an AskTellOptimizer nor a Trainer")
    cls.name = name
    _registered[name] = cls
    return cls


def describe(name: str) -> str:
    """One line about the optimiser (its ``description``)."""
    return getattr(get(name), "description", "").strip().splitlines()[0] if get(name).description else ""


def import_builtins() -> None:
    """Import every built-in optimiser module (registers their controller kinds)."""
    for name in BUILTIN:
        try:
            get(name)
        except ImportError:
            pass
