"""Evaluators: where trials run. One interface, three backends, bit-identical fitness on all.

* ``serial``: one live environment in this process.
* ``process`` (default): a pool of worker processes (``concurrent.futures``), each keeping
  one live environment between batches.
* ``ray``: Ray actors, each keeping one live environment; joins the cluster at
  ``ray_address`` or starts a local Ray when none is given.

Every trial is :func:`optimizers.api.rollout` on an environment built by
``problem.make_env()``; the environment rebuilds its world at each reset, so a trial's
result depends only on the controller and the problem, never on the worker that ran it.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
from abc import ABC, abstractmethod
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from .api import Controller, EpisodeResult, Problem, rollout

EVALUATORS = ("serial", "process", "ray")


class Evaluator(ABC):
    """Evaluates batches of controllers on one problem; results come back in order."""

    def __init__(self, problem: Problem, workers: int | None = None) -> None:
        if workers is not None and (not isinstance(workers, int) or workers < 1):
            raise ValueError(f"workers must be a positive integer; got {workers!r}")
        self.problem = problem
        self.workers = workers or default_workers()

    @abstractmethod
    def evaluate(self, controllers: Sequence[Controller]) -> list[EpisodeResult]: ...

    def close(self) -> None:
        pass

    def __enter__(self) -> Evaluator:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def default_workers() -> int:
    """One worker per core this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


class SerialEvaluator(Evaluator):
    def __init__(self, problem: Problem, workers: int | None = None) -> None:
        super().__init__(problem, 1)
        self._env = problem.make_env()

    def evaluate(self, controllers: Sequence[Controller]) -> list[EpisodeResult]:
        return [rollout(self._env, c, self.problem) for c in controllers]

    def close(self) -> None:
        self._env.close()


# -- process pool -------------------------------------------------------------------------------

_worker: dict[str, Any] = {}


def _start_worker(problem: dict[str, Any]) -> None:
    """Pool initializer: build the one environment this worker keeps for its whole life."""
    _worker["problem"] = p = Problem.from_dict(problem)
    _worker["env"] = p.make_env()


def _evaluate_in_worker(controllers: Sequence[Controller]) -> list[EpisodeResult]:
    return [rollout(_worker["env"], c, _worker["problem"]) for c in controllers]


def _start_method() -> str:
    """forkserver where available, else spawn: never fork a process that holds PyBullet clients."""
    return "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"


class ProcessEvaluator(Evaluator):
    """Worker processes started once (forkserver where available, else spawn: PyBullet and
    threads do not mix, and a forked PyBullet client is not safe). Each trial is one task:
    its overhead (about a millisecond) is small next to a trial's physics, and no worker
    idles while another finishes a long chunk."""

    def __init__(self, problem: Problem, workers: int | None = None) -> None:
        super().__init__(problem, workers)
        context = multiprocessing.get_context(_start_method())
        self._pool = ProcessPoolExecutor(self.workers, mp_context=context,
                                         initializer=_start_worker, initargs=(problem.to_dict(),))

    def evaluate(self, controllers: Sequence[Controller]) -> list[EpisodeResult]:
        return [r for one in self._pool.map(_evaluate_in_worker, [[c] for c in controllers]) for r in one]

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


# -- Ray ----------------------------------------------------------------------------------------

class _RolloutActor:
    """A Ray actor holding one live environment."""

    def __init__(self, problem: dict[str, Any]) -> None:
        _start_worker(problem)

    def evaluate(self, controllers: Sequence[Controller]) -> list[EpisodeResult]:
        return _evaluate_in_worker(controllers)


class RayEvaluator(Evaluator):
    """``workers`` Ray actors (1 CPU each). ``address=None`` starts (or reuses) a local Ray
    with ``workers`` CPUs; an address such as ``"ray://head:10001"`` or ``"auto"`` joins a cluster."""

    def __init__(self, problem: Problem, workers: int | None = None, address: str | None = None) -> None:
        super().__init__(problem, workers)
        import ray
        from ray.util import ActorPool

        self._ray = ray
        if not ray.is_initialized():
            if address is None:
                # A local Ray's workers import what this process can: controllers from
                # scripts and test folders as well as from installed packages. On a cluster,
                # install the package (and any plugin) on every node.
                path = {"PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
                ray.init(num_cpus=self.workers, include_dashboard=False, log_to_driver=False,
                         configure_logging=False, runtime_env={"env_vars": path})
            else:
                ray.init(address=address, log_to_driver=False)
        actor = ray.remote(num_cpus=1)(_RolloutActor)
        self._actors = [actor.remote(problem.to_dict()) for _ in range(self.workers)]
        self._pool = ActorPool(self._actors)

    def evaluate(self, controllers: Sequence[Controller]) -> list[EpisodeResult]:
        done = self._pool.map(lambda actor, one: actor.evaluate.remote(one), [[c] for c in controllers])
        return [r for one in done for r in one]

    def close(self) -> None:
        for a in self._actors:
            self._ray.kill(a)
        self._actors = []


def make_evaluator(kind: str, problem: Problem, workers: int | None = None,
                   ray_address: str | None = None) -> Evaluator:
    """The evaluator called ``kind`` (serial, process or ray)."""
    if kind == "serial":
        return SerialEvaluator(problem)
    if kind == "process":
        return ProcessEvaluator(problem, workers)
    if kind == "ray":
        return RayEvaluator(problem, workers, ray_address)
    raise ValueError(f"unknown evaluator {kind!r}; accepted: {', '.join(EVALUATORS)}")
