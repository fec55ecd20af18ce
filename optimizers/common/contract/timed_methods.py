"""A trainer's phases timed for ``humanoid-crawl bench``: its training and update methods report
each call's wall seconds to the bench's :data:`~optimizers.common.contract.bench_plan.PhaseTimer`
inside a block, and are the classes' own again when it ends. Only the clock is read: no number
of a run changes. A trainer's :class:`~optimizers.common.contract.bench_plan.BenchPlan` gives it as
``timed_phases`` (PPO's and SAC's: ``model.learn`` and each update, ``train``)."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from typing import Any

from .bench_plan import PhaseTimer


def timed_calls(method: Callable[..., Any], record: Callable[[float], None]) -> Callable[..., Any]:
    """``method``, calling ``record`` with the wall seconds of each call (raised or returned)."""
    def timed_method(*args: Any, **kwargs: Any) -> Any:
        start = time.perf_counter()
        try:
            return method(*args, **kwargs)
        finally:
            record(time.perf_counter() - start)
    return timed_method


def _reporter(timer: PhaseTimer, phase: str) -> Callable[[float], None]:
    return lambda seconds: timer(phase, seconds)


@contextmanager
def timed_methods(timer: PhaseTimer, phases: Mapping[tuple[type, str], str]) -> Iterator[None]:
    """Inside the block, each method ``phases`` names by ``(class, method name)`` reports each
    call's wall seconds to ``timer`` as its phase (``TRAINING_PHASE``, ``UPDATE_PHASE``); every
    method is its class's own again when the block ends, raised or not. The methods are all
    looked up before any is replaced, so that a subclass's own method and the base class's are
    each timed once; one a class inherits is timed on that class and left inherited again."""
    originals = {(cls, name): (getattr(cls, name), name in vars(cls)) for cls, name in phases}
    try:
        for (cls, name), phase in phases.items():
            setattr(cls, name, timed_calls(originals[cls, name][0], _reporter(timer, phase)))
        yield
    finally:
        for (cls, name), (method, own) in originals.items():
            if own:
                setattr(cls, name, method)
            elif name in vars(cls):
                delattr(cls, name)
