"""``humanoid-crawl bench`` (``make bench``): every speed claim of the README, measured side by side in one run.

1. The environment: ``env.step`` against raw ``stepSimulation`` of the same model
   (:mod:`humanoid_crawl_env.bench`).
2. Trials of the paper's GA (its first generation: random oscillator graphs, 20 s each)
   through each evaluator, against raw PyBullet stepping the very same torques for the same
   simulated time, in one process and in two processes at once. Rates are simulated seconds
   per wall second; evaluators are timed after start-up (reported apart), since a run starts
   them once.
3. From the process-pool rate: how long the paper's protocol (10,000 trials of 20 s) takes here.
"""

from __future__ import annotations

import functools
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from collections.abc import Callable
from typing import Any

import numpy as np

from . import registry
from .controllers import OpenLoopController
from .problem import Problem
from .evaluation import _start_method, make_evaluator

PAPER_TRIALS = 10_000


def _raw_trials(controllers: list[OpenLoopController], problem: Problem) -> float:
    """Wall seconds of bare physics for these controllers' torques, one trial after another
    (the world is built outside the timing; only stepping is timed)."""
    from humanoid_crawl_env.bench import step_raw
    from humanoid_crawl_env.env import HumanoidCrawlEnv

    env = HumanoidCrawlEnv(**problem.env_kwargs)
    times = np.arange(problem.episode_steps) / problem.control_hz
    elapsed = 0.0
    for controller in controllers:
        torques = [(np.clip(a, -1, 1) * env.strength).tolist() for a in controller.actions(times)]
        env.reset(seed=0)
        start = time.perf_counter()
        for tau in torques:
            step_raw(env, tau)
        elapsed += time.perf_counter() - start
    env.close()
    return elapsed


def _raw_in_processes(controllers: list, problem: Problem, processes: int) -> float:
    """Wall seconds for ``processes`` processes to step their share of the trials at once:
    the slowest process's own stepping time (world building and start-up excluded)."""
    share = [controllers[i::processes] for i in range(processes)]
    with ProcessPoolExecutor(processes, mp_context=multiprocessing.get_context(_start_method())) as pool:
        return max(pool.map(_raw_trials, share, [problem] * processes))


def _timed(fn: Callable[..., Any], *args: Any) -> float:
    start = time.perf_counter()
    fn(*args)
    return time.perf_counter() - start


def evaluator_rates(trials: int = 24, workers: int = 2, problem: Problem | None = None,
                    repeats: int = 2) -> dict[str, Any]:
    """Simulated seconds per wall second of GA trials on each backend, and of raw physics."""
    problem = problem or Problem()
    ga = registry.get("ga")
    controllers = ga(ga.Config(), problem, seed=0).ask()[:trials]
    sim = trials * problem.episode_seconds
    rates: dict[str, Any] = {"trials": trials, "sim_seconds": sim, "workers": workers}
    evaluators = {}
    for kind, n in (("serial", 1), ("process", workers), ("ray", workers)):
        start = time.perf_counter()
        evaluators[kind] = make_evaluator(kind, problem, workers=n)
        evaluators[kind].evaluate(controllers[:n])  # every worker up and warm
        rates[f"{kind} start-up s"] = time.perf_counter() - start
    timings: dict[str, Callable[[], float]] = {  # each returns wall seconds
        "raw, 1 process": lambda: _raw_trials(controllers, problem),
        f"raw, {workers} processes": lambda: _raw_in_processes(controllers, problem, workers),
        **{kind: functools.partial(_timed, ev.evaluate, controllers) for kind, ev in evaluators.items()},
    }
    best = {name: float("inf") for name in timings}
    for _ in range(repeats):  # interleaved; the fastest of each is the least disturbed
        for name, fn in timings.items():
            best[name] = min(best[name], fn())
    for ev in evaluators.values():
        ev.close()
    rates |= {name: sim / seconds for name, seconds in best.items()}
    return rates


def main(seconds: float = 20.0, repeats: int = 5, trials: int = 24, workers: int = 2) -> None:
    from humanoid_crawl_env import bench as env_bench

    env_bench.main(["--seconds", str(seconds), "--repeats", str(repeats)])
    r = evaluator_rates(trials, workers)
    raw1, raw2 = r["raw, 1 process"], r[f"raw, {workers} processes"]
    print(f"\nGA trials (generation 0, {trials} x 20 s), simulated s per wall s")
    print(f"{'backend':24s} {'sim s / s':>10s} {'start-up s':>10s}")
    for name in ("raw, 1 process", f"raw, {workers} processes", "serial", "process", "ray"):
        startup = r.get(f"{name} start-up s")
        print(f"{name:24s} {r[name]:10.1f} {'' if startup is None else f'{startup:10.2f}'}")
    print("ratios")
    print(f"  serial / raw 1 process          {r['serial'] / raw1:6.3f}   (goal >= 0.9)")
    print(f"  process / raw {workers} processes       {r['process'] / raw2:6.3f}   (goal >= 0.9)")
    print(f"  process / serial                {r['process'] / r['serial']:6.3f}   (goal >= 1.8 on 2 cores)")
    print(f"  ray / process                   {r['ray'] / r['process']:6.3f}   (goal >= 0.85)")
    ga_trials = 100 + 99 * 80  # survivors are not simulated again (§2.3)
    for n, what in ((PAPER_TRIALS, "the paper's 100 x 100 trials"), (ga_trials, "our GA, survivors not re-run")):
        print(f"paper protocol, {what} ({n} x 20 s) on the process pool: "
              f"about {n * 20.0 / r['process'] / 3600:.1f} h here")
