"""Optimisers by short name: the built-in ones, ones registered in code, and third-party
plugins found through the entry-point group ``humanoid_crawl.optimizers``.

A third-party package declares, in its ``pyproject.toml``::

    [project.entry-points."humanoid_crawl.optimizers"]
    my_search = "my_package.module:MySearch"

and ``humanoid-crawl run my_search`` finds it; no ``@register`` is needed beside an entry
point (``register`` is for a class defined in a script or a notebook). Entry points are
imported only when named, or when ``humanoid-crawl list`` shows every description.

A broken plugin breaks only itself: a name claimed twice, an entry point to a missing module,
or a class that is not a valid optimiser is an error when that name is used, and
:func:`entries` (``humanoid-crawl list``) shows it with its reason; every other name works.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Union

from .plugin import AskTellOptimizer, PluginError, Trainer, class_problems

ENTRY_POINT_GROUP = "humanoid_crawl.optimizers"
OptimizerClass = Union[type[AskTellOptimizer], type[Trainer]]

BUILTIN: dict[str, str] = {
    "ga": "optimizers.oscillator_ga:OscillatorGA",
    "cma": "optimizers.cma_es:CMAES",
    "ppo": "optimizers.ppo:PPOTrainer",
    "sac": "optimizers.sac:SACTrainer",
}
"""Built-in optimisers, as import paths so that naming one imports only it."""

_registered: dict[str, OptimizerClass] = {}
_loaded: dict[str, OptimizerClass] = {}


@dataclass(frozen=True)
class Entry:
    """One optimiser name and where it comes from. ``problem`` says why it cannot be used
    (a second claim on the name), or is None; an import is only tried by :func:`get`."""

    name: str
    source: str
    """``module:attribute``."""
    origin: str
    """``built-in``, ``entry point of <distribution>`` or ``registered in code``."""
    problem: str | None = None
    ignored: tuple[str, ...] = ()
    """Other claims on a built-in name (they are ignored: a plugin cannot replace ``ga``)."""


def _path(cls: type) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


def entries() -> dict[str, Entry]:
    """Every known name, sorted; never raises. A name with two different sources is an
    entry whose ``problem`` names both."""
    claims: dict[str, list[tuple[str, str]]] = {}
    for name, source in BUILTIN.items():
        claims.setdefault(name, []).append((source, "built-in"))
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        dist = ep.dist.name if ep.dist is not None else "an unknown package"
        claims.setdefault(ep.name, []).append((ep.value, f"entry point of {dist}"))
    for name, cls in _registered.items():
        claims.setdefault(name, []).append((_path(cls), "registered in code"))
    out = {}
    for name in sorted(claims):
        sources = list(dict.fromkeys(s for s, _ in claims[name]))  # the same source twice is one claim
        source, origin = claims[name][0]
        problem = None
        if origin == "built-in":  # a built-in name stays the built-in; other claims only break themselves
            ignored = tuple(f"{s} ({o})" for s, o in claims[name][1:] if s != source)
            out[name] = Entry(name, source, origin, None, ignored)
            continue
        if len(sources) > 1:
            problem = f"optimizer name {name!r} is claimed twice: " + " and ".join(
                f"by {s} ({o})" for s, o in claims[name])
        out[name] = Entry(name, source, origin, problem)
    return out


def available() -> list[str]:
    """All optimiser names, sorted (broken ones included: :func:`get` says what is wrong)."""
    return list(entries())


def register(name: str):
    """Class decorator registering an optimiser under ``name`` (for a class defined in a
    script or notebook; a package uses an entry point instead). A name already taken by
    another class is an error."""

    def decorate(cls: OptimizerClass) -> OptimizerClass:
        problems = class_problems(cls)
        if problems:
            raise PluginError(f"optimizer {name!r} ({_path(cls) if isinstance(cls, type) else cls!r}): "
                              + "; ".join(problems))
        entry = entries().get(name)
        if entry is not None and entry.origin == "built-in" and entry.source != _path(cls):
            raise ValueError(f"optimizer name {name!r} is already taken by {entry.source} ({entry.origin})")
        if entry is not None and entry.source != _path(cls) and _registered.get(name) is not cls:
            raise ValueError(f"optimizer name {name!r} is already taken by {entry.source} ({entry.origin})")
        cls.name = name
        _registered[name] = cls
        return cls

    return decorate


def unregister(name: str) -> None:
    """Forget an optimiser registered in code (tests register theirs inside a fixture)."""
    _registered.pop(name, None)


@contextmanager
def registered(name: str, cls: OptimizerClass) -> Iterator[OptimizerClass]:
    """``with registered("mine", Mine): ...``: the class is registered inside the block only."""
    register(name)(cls)
    try:
        yield cls
    finally:
        unregister(name)


def found_by_name(name: str) -> bool:
    """Whether a new Python process finds ``name`` as this one does: a built-in or an entry
    point, not a class registered in code (a script's or a test's, known to its process only)."""
    entry = entries().get(name)
    return entry is not None and entry.origin != "registered in code"


def get(name: str) -> OptimizerClass:
    """The optimiser class called ``name``, importing only its module. An unknown name, a
    name claimed twice, an import that fails, or a class that is not a valid optimiser is
    one clear error naming the optimiser."""
    all_entries = entries()
    entry = all_entries.get(name)
    if entry is None:
        raise ValueError(f"unknown optimizer {name!r}; available: {', '.join(all_entries)}")
    if entry.problem is not None:
        raise PluginError(entry.problem)
    if name in _registered and entry.origin != "built-in":
        return _registered[name]
    cached = _loaded.get(name)
    if cached is not None and _path(cached) == entry.source:
        return cached
    module, _, attr = entry.source.partition(":")
    try:
        obj = importlib.import_module(module)
        for part in attr.split(".") if attr else []:
            obj = getattr(obj, part)
    except (Exception, SystemExit) as e:  # an entry point to a missing module or attribute, or a module that raises
        raise PluginError(f"optimizer {name!r} ({entry.source}, {entry.origin}) cannot be imported: "
                          f"{type(e).__name__}: {e}") from e
    problems = class_problems(obj)
    if problems:
        raise PluginError(f"optimizer {name!r} ({entry.source}, {entry.origin}) " + "; ".join(problems))
    obj.name = name
    _loaded[name] = obj
    return obj


def source(name: str) -> str:
    """Where ``name`` comes from (``module:attribute``); the record a ``best.json`` keeps."""
    entry = entries().get(name)
    if entry is None:
        raise ValueError(f"unknown optimizer {name!r}; available: {', '.join(available())}")
    return entry.source


def describe(name: str) -> str:
    """The first line of the optimiser's ``description``."""
    return get(name).description.strip().splitlines()[0]
