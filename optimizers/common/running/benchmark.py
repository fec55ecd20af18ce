"""``humanoid-crawl bench`` (``make bench``): every speed figure of docs/benchmarks.md, measured side by side in one run.

1. The environment: ``env.step`` against raw ``stepSimulation`` of the same model
   (:mod:`humanoid_crawl_env.bench`).
2. Trials of the paper's GA (its first generation: random oscillator graphs, 20 s each)
   through each evaluator, against raw PyBullet stepping the very same torques for the same
   simulated time, in one process and in two processes at once. Rates are simulated seconds
   per wall second; evaluators are timed after start-up (reported apart), since a run starts
   them once.
3. From the process-pool rate: how long the paper's protocol (10,000 trials of 20 s) takes here.
4. Varied worlds (§4): the same GA trials on rough ground and with the injury tally against
   the flat plane without it, in one process; an evaluation of K = 3 scenarios against the
   same 3 trials run one by one; the robustness suite on the process pool against serial.
5. Closed-loop trials (§4's sensor nodes, ``ga:sensory``) against raw physics stepping the
   very torques they applied, in one process; open-loop trials beside them the same way.
6. Training, for every registered trainer that offers a plan (:meth:`~.plugin.Trainer.bench`):
   its settings through the harness, in simulated seconds per wall second of the whole run and
   of its training alone, against the raw physics of two processes from (2). PPO's: with its
   first defaults (2 environments, SB3's Adam loop), with rl-zoo3's 8 environments (4 in each
   of 2 workers), with fused Adam on top, with 4 of the 8 stepped in the trainer's own process
   (today's defaults), and with its update compiled.
7. Exporting a 20 s gait (``humanoid-crawl export``): the whole command's work for each format
   (the trial, the loop cut, the file), and the trial and the encoding apart, in one process.
8. The steering controller's cost per control step; the MuJoCo twin against PyBullet on the
   same trials; the cross-engine problem's two halves on one pool, the MuJoCo half against a
   MuJoCo-only pool (:func:`cross_engine_rates`); the muscle body against its torque motors.
"""

from __future__ import annotations

import functools
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor
from collections.abc import Callable
from typing import Any

import numpy as np

from ..contract import registry
from ..contract.bench_plan import TRAINING_PHASE, UPDATE_PHASE, BenchPlan
from ..contract.controllers import OpenLoopController
from ..contract.plugin import PluginError, Trainer
from ..contract.problem import Problem
from ..trials.evaluation import make_evaluator, process_start_method
from ..trials.robustness import run_suite
from ..trials.scenarios import evaluate_on_scenarios, scenario_seeds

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
    with ProcessPoolExecutor(processes, mp_context=multiprocessing.get_context(process_start_method())) as pool:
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


WORLDS = {"flat (the paper's)": {}, "rough ground": {"terrain": "rough"}, "injury tally": {"injury": True},
          "slope 5 degrees": {"terrain": "slope"}}


def varied_world_rates(trials: int = 12, workers: int = 2, repeats: int = 2) -> dict[str, Any]:
    """Simulated seconds per wall second of GA trials in each world of :data:`WORLDS` (one
    process, reset included: a rough world is drawn and built at every reset); the wall
    seconds of K = 3 scenario evaluations against the same trials one by one, and of the
    robustness suite serially and on the pool."""
    problem = Problem()
    ga = registry.get("ga")
    controllers = ga(ga.Config(), problem, seed=0).ask()[:trials]
    sim = trials * problem.episode_seconds
    evaluators = {name: make_evaluator("serial", problem.with_env_kwargs(**kw)) for name, kw in WORLDS.items()}
    for ev in evaluators.values():
        ev.evaluate(controllers[:1])
    best = {name: float("inf") for name in WORLDS}
    for _ in range(repeats):  # interleaved; the fastest of each is the least disturbed
        for name, ev in evaluators.items():
            best[name] = min(best[name], _timed(ev.evaluate, controllers, None, list(range(trials))))
    for ev in evaluators.values():
        ev.close()
    out: dict[str, Any] = {name: sim / seconds for name, seconds in best.items()}

    robust = Problem.preset("robust")
    k = robust.scenarios
    few = controllers[: max(1, trials // k)]
    seeds = scenario_seeds(0, 0, k)
    pool = make_evaluator("process", robust, workers=workers)
    serial = make_evaluator("serial", robust)
    try:
        pool.evaluate(controllers[:workers])
        scenario_fn = functools.partial(evaluate_on_scenarios, pool, few, robust, seeds)
        one_by_one = functools.partial(pool.evaluate, [c for c in few for _ in seeds], None, seeds * len(few))
        suite_pool = functools.partial(run_suite, controllers[0], problem, pool, 2)
        suite_serial = functools.partial(run_suite, controllers[0], problem, serial, 2)
        timings = {"K=3 scenario evaluations": scenario_fn, "the same trials, one batch": one_by_one,
                   "suite, process pool": suite_pool, "suite, serial": suite_serial}
        wall = {name: float("inf") for name in timings}
        for _ in range(repeats):
            for name, fn in timings.items():
                wall[name] = min(wall[name], _timed(fn))
    finally:
        pool.close()
        serial.close()
    return out | {f"{name} s": seconds for name, seconds in wall.items()} | {"scenario controllers": len(few)}


def engine_rates(trials: int = 24, workers: int = 2, repeats: int = 2) -> dict[str, float] | None:
    """Simulated seconds per wall second of the same GA trials on PyBullet's process pool, on
    MuJoCo's process pool, and batched through ``mujoco.rollout`` on ``workers`` threads (None
    without the mujoco package)."""
    try:
        from humanoid_crawl_env.mujoco_twin import rollout_measures
    except ImportError:
        return None
    import gymnasium as gym

    problem, twin = Problem(), Problem(env_kwargs={"engine": "mujoco"})
    ga = registry.get("ga")
    controllers = ga(ga.Config(), problem, seed=0).ask()[:trials]
    times = np.arange(problem.episode_steps) / problem.control_hz
    actions = np.stack([c.actions(times) for c in controllers])
    env = gym.make(twin.env_id, **twin.env_kwargs).unwrapped
    pools = {"PyBullet, process pool": make_evaluator("process", problem, workers=workers),
             "MuJoCo, process pool": make_evaluator("process", twin, workers=workers)}
    for ev in pools.values():
        ev.evaluate(controllers[:workers])  # every worker up and warm

    def batched() -> None:
        env.reset(seed=0)
        rollout_measures(env, actions, threads=workers)

    timings = {**{name: functools.partial(_timed, ev.evaluate, controllers) for name, ev in pools.items()},
               f"MuJoCo, mujoco.rollout, {workers} threads": functools.partial(_timed, batched)}
    best = {name: float("inf") for name in timings}
    for _ in range(repeats):
        for name, fn in timings.items():
            best[name] = min(best[name], fn())
    for ev in pools.values():
        ev.close()
    env.close()
    return {name: trials * problem.episode_seconds / seconds for name, seconds in best.items()}


def cross_engine_rates(controllers: int = 6, workers: int = 2, repeats: int = 2,
                       problem: Problem | None = None) -> dict[str, float] | None:
    """Simulated seconds per wall second of the cross-engine problem's trials (``--problem
    cross-engine``: the robust worlds, K / E of them in each engine) for ``controllers`` of the
    GA's first generation, on one process pool of that problem: the whole batch as an evaluation
    runs it (its engines' trials mixed), its PyBullet half alone and its MuJoCo half alone on the
    same warm pool, and the MuJoCo half on a pool of the MuJoCo twin's problem alone, the rate
    issue 51 asks the MuJoCo half to keep (``problem``: another cross-engine problem, shorter
    trials in a test). None without the mujoco package."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return None
    from ..trials.cross_engine import engine_trials

    problem = problem or Problem.preset("cross-engine")
    ga = registry.get("ga")
    batch = ga(ga.Config(), problem, seed=0).ask()[:controllers]
    seeds = scenario_seeds(0, 0, problem.worlds)
    trials = engine_trials(batch, problem, seeds)
    pybullet, twin = problem.engine_problems()
    halves = {one.env_kwargs["engine"]: [t for t in trials if t[1] == one] for one in (pybullet, twin)}
    shared = make_evaluator("process", problem, workers=workers)
    alone = make_evaluator("process", twin, workers=workers)
    try:
        shared.evaluate_trials(trials[:2 * workers])  # every worker up, with both engines' envs built
        alone.evaluate_trials(halves["mujoco"][:workers])
        timings = {"mixed batch": functools.partial(_timed, shared.evaluate_trials, trials),
                   "PyBullet half": functools.partial(_timed, shared.evaluate_trials, halves["pybullet"]),
                   "MuJoCo half": functools.partial(_timed, shared.evaluate_trials, halves["mujoco"]),
                   "MuJoCo half, MuJoCo-only pool": functools.partial(_timed, alone.evaluate_trials, halves["mujoco"])}
        best = {name: float("inf") for name in timings}
        for _ in range(repeats):  # interleaved; the fastest of each is the least disturbed
            for name, fn in timings.items():
                best[name] = min(best[name], fn())
    finally:
        shared.close()
        alone.close()
    trial = problem.episode_seconds
    sizes = {"mixed batch": len(trials), "PyBullet half": len(halves["pybullet"]),
             "MuJoCo half": len(halves["mujoco"]), "MuJoCo half, MuJoCo-only pool": len(halves["mujoco"])}
    return {name: sizes[name] * trial / seconds for name, seconds in best.items()} | \
        {f"{name} s": seconds for name, seconds in best.items()} | {"trials": float(len(trials)), "trial s": trial}


def print_cross_engine(workers: int = 2, repeats: int = 5) -> None:
    """The cross-engine section of the bench (:func:`cross_engine_rates`, the fastest of
    ``repeats``: its batches are short, and this shared host's rates scatter), printed."""
    x = cross_engine_rates(workers=workers, repeats=repeats)
    if x is None:
        print("\nthe cross-engine problem: not measured (the mujoco package is not installed)")
        return
    print(f"\nthe cross-engine problem (issue 51): {int(x['trials'])} GA trials of {x['trial s']:g} s, robust worlds, "
          f"each world in both engines, process pool of {workers}; simulated s per wall s")
    for name in ("mixed batch", "PyBullet half", "MuJoCo half", "MuJoCo half, MuJoCo-only pool"):
        print(f"{name:34s} {x[name]:10.1f}")
    print("ratios")
    halves = x["PyBullet half s"] + x["MuJoCo half s"]
    print(f"  mixed / its halves one after the other, wall  {x['mixed batch s'] / halves:6.3f}   (goal <= 1.05: "
          f"nothing lost mixing the engines)")
    print(f"  MuJoCo half: shared pool / MuJoCo-only pool   {x['MuJoCo half'] / x['MuJoCo half, MuJoCo-only pool']:6.3f}"
          f"   (goal >= 0.95: the MuJoCo half at the MuJoCo pool's rate)")
    print(f"  MuJoCo half / PyBullet half, per sim s        {x['MuJoCo half'] / x['PyBullet half']:6.3f}")


def loop_rates(trials: int = 12, repeats: int = 2) -> dict[str, float]:
    """Wall seconds per simulated second, in one process, of closed-loop trials (``ga:sensory``'s
    generation 0, six sensors a graph, on the flat world with ``contact_sensors``) and of
    open-loop ones (``ga:integral``'s), each against raw physics stepping the very torques
    those trials applied (the closed-loop ones recorded from a first run). Worlds are built
    outside the timing; only the trials are timed."""
    from humanoid_crawl_env.bench import step_raw

    problem = Problem(env_kwargs={"contact_sensors": True})
    ga = registry.get("ga")
    loops = {"closed loop (ga:sensory)": ga(ga.preset("sensory", initial_sensors=6), problem, seed=0).ask()[:trials],
             "open loop (ga:integral)": ga(ga.preset("integral"), problem, seed=0).ask()[:trials]}
    env = problem.make_env().unwrapped
    steps = problem.episode_steps
    times = np.arange(steps) / problem.control_hz

    def trial(controller: Any, record: list | None = None) -> float:
        obs, _ = env.reset(seed=0)
        if isinstance(controller, OpenLoopController):
            actions = controller.actions(times)
            start = time.perf_counter()
            env.play(actions)
            elapsed = time.perf_counter() - start
            if record is not None:
                record.extend(actions)
            return elapsed

        def act(o: np.ndarray, t: float) -> np.ndarray:
            a = controller.act(o, t)
            if record is not None:
                record.append(a)
            return a
        start = time.perf_counter()
        env.play_policy(act, steps, obs)
        return time.perf_counter() - start

    torques = {}
    for name, controllers in loops.items():
        torques[name] = []
        for c in controllers:
            applied: list[np.ndarray] = []
            trial(c, applied)
            torques[name].append([(np.clip(a, -1, 1) * env.strength).tolist() for a in applied])

    def raw(name: str) -> float:
        elapsed = 0.0
        for sequence in torques[name]:
            env.reset(seed=0)
            start = time.perf_counter()
            for tau in sequence:
                step_raw(env, tau)
            elapsed += time.perf_counter() - start
        return elapsed

    timings: dict[str, Callable[[], float]] = {}
    for name, controllers in loops.items():
        timings[name] = functools.partial(lambda cs: sum(trial(c) for c in cs), controllers)
        timings[f"raw physics of {name.split(' (')[0]}"] = functools.partial(raw, name)
    best = {name: float("inf") for name in timings}
    for _ in range(repeats):  # interleaved; the fastest of each is the least disturbed
        for name, fn in timings.items():
            best[name] = min(best[name], fn())
    env.close()
    return {name: seconds / (trials * problem.episode_seconds) for name, seconds in best.items()}


def every_env_in_a_worker(n_envs: int, cores: int) -> tuple[int, int]:
    """The harness's layout before :func:`~optimizers.common.running.runner.vec_env_layout`: every environment
    in a worker, one worker a core (:attr:`~optimizers.common.contract.bench_plan.BenchSetting.every_env_in_a_worker`)."""
    return 0, min(n_envs, cores)


def trainer_plans() -> dict[str, tuple[type[Trainer], BenchPlan]]:
    """Every registered trainer that offers the bench a plan (:meth:`Trainer.bench`), by name, with
    it. A name that cannot be imported (a broken plugin) is left out: ``humanoid-crawl list`` says why."""
    plans = {}
    for name in registry.available():
        try:
            cls = registry.get(name)
        except PluginError:
            continue
        if issubclass(cls, Trainer):
            plan = cls.bench()
            if plan is not None:
                plans[name] = (cls, plan)
    return plans


def timed_run(name: str, plan: BenchPlan, setting: str, run_dir: Any,
              budget_seconds: float | None = None) -> tuple[float, float, float]:
    """One run of the trainer ``name`` in the setting ``setting`` of its ``plan`` on the paper's
    problem, seed 0, in ``run_dir``, inside ``plan.timed_phases``: ``(simulated s per wall s of the
    whole run, of its training alone, of its training steady)``. The whole run includes start-up
    (imports, worker processes, the model) and the final evaluation; training alone is the
    trainer's :data:`~.bench_plan.TRAINING_PHASE`; *steady* leaves out what the first
    :data:`~.bench_plan.UPDATE_PHASE` took more than the median of the others (compiling, warming
    up), which is what a long run's simulated seconds cost. ``budget_seconds``: the plan's, unless
    given. Raises :class:`~optimizers.common.running.runner.RunFailed` if the run fails."""
    from . import runner
    from ..contract.problem import Budget

    chosen = plan.settings[setting]
    phases: dict[str, list[float]] = {TRAINING_PHASE: [], UPDATE_PHASE: []}

    def timer(phase: str, seconds: float) -> None:
        phases.setdefault(phase, []).append(seconds)

    layout = runner.vec_env_layout
    if chosen.every_env_in_a_worker:
        runner.vec_env_layout = every_env_in_a_worker
    try:
        with plan.timed_phases(timer):
            start = time.perf_counter()
            result = runner.run(name, Problem(), Budget(budget_seconds or plan.budget_seconds), seed=0,
                                run_dir=run_dir, options=dict(chosen.options), progress=False)
            whole = time.perf_counter() - start
    finally:
        runner.vec_env_layout = layout
    learning, updates = phases[TRAINING_PHASE], phases[UPDATE_PHASE]
    if not learning:
        raise PluginError(f"{name}: the bench's run of {setting!r} reported no {TRAINING_PHASE!r} phase")
    trained = result.sim_seconds_used - Problem().evaluation_seconds  # the steps, not the evaluation
    first_extra = max(0.0, updates[0] - float(np.median(updates[1:]))) if len(updates) > 2 else 0.0
    return result.sim_seconds_used / whole, trained / sum(learning), trained / (sum(learning) - first_extra)


def trainer_rates(name: str, plan: BenchPlan, repeats: int = 2) -> dict[str, tuple[float, float, float]]:
    """For each available setting of ``plan``, :func:`timed_run`'s three rates, the fastest of
    ``repeats`` runs each (interleaved: the fastest is the least disturbed; the runs of a setting
    give the same result). An optional setting whose run fails is left out, with its error."""
    import tempfile
    from pathlib import Path

    from . import runner

    settings = [setting for setting, s in plan.settings.items() if s.available]
    rates = {setting: (0.0, 0.0, 0.0) for setting in settings}
    with tempfile.TemporaryDirectory(prefix=f"humanoid-crawl-bench-{name}-") as tmp:
        for repeat in range(repeats):
            order = list(enumerate(settings))  # every other repeat backwards: no setting always last
            for k, setting in order[::-1] if repeat % 2 else order:
                if setting not in rates:
                    continue
                try:
                    new = timed_run(name, plan, setting, Path(tmp) / f"{k}-{repeat}")
                except runner.RunFailed as e:
                    if not plan.settings[setting].optional:
                        raise
                    print(f"{setting} left out: {e}")  # e.g. a compiler that is there but cannot build
                    del rates[setting]
                    continue
                rates[setting] = tuple(max(a, b) for a, b in zip(rates[setting], new))  # type: ignore[assignment]
    return rates


def print_trainer(plan: BenchPlan, rates: dict[str, tuple[float, float, float]], raw2: float, workers: int) -> None:
    """A trainer's section of the bench: ``rates`` (:func:`trainer_rates`) as ``plan`` says, beside
    ``raw2``, the raw physics rate of ``workers`` processes."""
    print(f"\n{plan.title}, simulated s per wall s: of the whole run (start-up and one evaluation included), "
          f"of its training alone ({plan.training}), and of its training less the first update's excess "
          f"(steady: {plan.steady})")
    print(f"{'setting':38s} {'whole run':>10s} {'training':>10s} {'steady':>10s}")
    for setting, rate in rates.items():
        print(f"{setting:38s} " + " ".join(f"{r:10.1f}" for r in rate))
    print(f"{f'raw, {workers} processes (GA trials)':38s} {raw2:10.1f}")
    print(f"ratios{'':34s}{'whole run':>10s} {'training':>10s} {'steady':>10s}")
    for ratio in plan.ratios:
        if ratio.numerator in rates and ratio.denominator in rates:
            print(f"  {ratio.label:36s}" + "".join(f" {x / y:10.3f}" for x, y in
                                                  zip(rates[ratio.numerator], rates[ratio.denominator])) + ratio.goal)
    for note in dict.fromkeys(s.missing_note for setting, s in plan.settings.items()
                              if setting not in rates and s.missing_note):
        print(f"  ({note})")
    for setting, label in ((plan.reference, plan.reference_label), *plan.also_against_raw):
        if setting in rates:
            now = rates[setting]
            print(f"  {f'{label} / raw {workers} processes':36s} {now[0] / raw2:10.3f} "
                  f"{now[1] / raw2:10.3f} {now[2] / raw2:10.3f}")
    for line in plan.notes(rates) if plan.notes is not None else ():
        print(line)


def print_trainers(raw2: float, workers: int, only: str | None = None) -> None:
    """The section of every trainer that offers a plan (section 6), or of ``only`` (a name)."""
    plans = trainer_plans()
    if only is not None and only not in plans:
        raise ValueError(f"{only!r} offers the bench no plan; trainers that do: {', '.join(plans) or 'none'}")
    for name, (_, plan) in plans.items():
        if only is None or name == only:
            print_trainer(plan, trainer_rates(name, plan), raw2, workers)


EXPORT_TARGET_S = 2.0
"""Wall seconds an export of a 20 s gait should take at most, in any format."""


def export_rates(repeats: int = 3) -> dict[str, float]:
    """Wall seconds (the best of ``repeats``) of exporting a 20 s gait: a first-generation GA
    graph saved as a best.json, exported whole by :func:`~.export.export_gait` to each format,
    and the trial (:func:`~.motion.record`) and each format's encoding alone."""
    import tempfile
    from pathlib import Path

    from ..graphs.controller_files import save_controller
    from ..gaits.export import FORMATS, encode, export_gait
    from ..gaits.gait_loop import base_frequency_hz, cut_loop
    from ..gaits.motion import record

    problem = Problem()
    ga = registry.get("ga")
    controller = ga(ga.Config(), problem, seed=0).ask()[0]
    out: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as folder:
        best = Path(folder) / "best.json"
        save_controller(best, controller, problem)
        for fmt, suffix in FORMATS.items():
            out[f"export --format {fmt}"] = min(
                _timed(export_gait, best, fmt, Path(folder) / f"gait{suffix}") for _ in range(repeats))
        out["the trial alone"] = min(_timed(record, controller, problem) for _ in range(repeats))
        motion = record(controller, problem)
        loop = cut_loop(motion, *base_frequency_hz(controller), 2.0)
        out["the loop cut alone"] = min(_timed(cut_loop, motion, *base_frequency_hz(controller), 2.0)
                                        for _ in range(repeats))
        clip = motion.window(loop.first, loop.first + loop.frames)
        for fmt in FORMATS:
            out[f"encoding {fmt} alone ({clip.frames} frames)"] = min(_timed(encode, clip, fmt, {})
                                                                      for _ in range(repeats))
    return out


def print_export(repeats: int = 3) -> None:
    x = export_rates(repeats)
    print(f"\nexporting a 20 s gait (humanoid-crawl export, one process), wall s, best of {repeats}")
    for name, seconds in x.items():
        goal = f"   (goal <= {EXPORT_TARGET_S:g})" if name.startswith("export") else ""
        print(f"{name:40s} {seconds:8.3f}{goal}")


def main(seconds: float = 20.0, repeats: int = 5, trials: int = 24, workers: int = 2, only: str | None = None) -> None:
    from humanoid_crawl_env import bench as env_bench

    if only == "export":  # section 7 alone
        print_export()
        return
    if only == "env":  # section 1 alone: the envs' steps (the navigation env's among them)
        env_bench.main(["--seconds", str(seconds), "--repeats", str(repeats)])
        return
    if only == "steering":  # the gait library's steering controller alone
        from optimizers.library.bench import print_steering

        print_steering()
        return
    if only == "cross-engine":  # the cross-engine problem's halves alone
        print_cross_engine(workers, repeats)
        return
    if only == "muscles":  # the MuJoCo muscle body against its torque motors alone
        from humanoid_crawl_env.muscle_bench import print_muscles

        print_muscles(seconds, repeats)
        return

    if only is not None:  # one trainer's section alone, beside the raw physics it is compared with
        problem = Problem()
        ga = registry.get("ga")
        controllers = ga(ga.Config(), problem, seed=0).ask()[:trials]
        seconds_raw = min(_raw_in_processes(controllers, problem, workers) for _ in range(2))
        print_trainers(trials * problem.episode_seconds / seconds_raw, workers, only)
        return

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
    v = varied_world_rates(max(3, trials // 2), workers)
    flat = v["flat (the paper's)"]
    print(f"\nvaried worlds (§4): GA trials ({max(3, trials // 2)} x 20 s, resets included), one process")
    print(f"{'world':24s} {'sim s / s':>10s} {'cost / flat':>12s}")
    for name in WORLDS:
        print(f"{name:24s} {v[name]:10.1f} {flat / v[name]:12.3f}")
    print("ratios")
    print(f"  rough / flat, per sim s         {flat / v['rough ground']:6.3f}   (goal <= 1.3)")
    print(f"  injury tally / none, per sim s  {flat / v['injury tally']:6.3f}   (goal <= 1.1)")
    print(f"  K=3 evaluations / their trials  {v['K=3 scenario evaluations s'] / v['the same trials, one batch s']:6.3f}"
          f"   (goal 1.0: K scenarios cost K trials; {v['scenario controllers']} controllers, robust problem, pool)")
    print(f"  suite: serial / process pool    {v['suite, serial s'] / v['suite, process pool s']:6.3f}"
          f"   (goal >= 1.8 on 2 cores; {v['suite, process pool s']:.1f} s for one best, 2 episodes a condition)")
    c = loop_rates(max(3, trials // 2))
    print(f"\nclosed-loop trials (§4 sensor nodes): {max(3, trials // 2)} x 20 s, one process, flat world "
          "with contact sensors")
    print(f"{'trials':34s} {'ms per sim s':>12s} {'ratio to raw':>12s}")
    for loop in ("closed loop", "open loop"):
        name = next(n for n in c if n.startswith(loop))
        raw_cost = c[f"raw physics of {loop}"]
        print(f"{name:34s} {c[name] * 1e3:12.1f} {c[name] / raw_cost:12.3f}")
        print(f"{'  raw physics, the same torques':34s} {raw_cost * 1e3:12.1f} {1.0:12.3f}")
    closed = next(n for n in c if n.startswith("closed loop"))
    print("ratios")
    print(f"  closed-loop trial / raw physics {c[closed] / c['raw physics of closed loop']:6.3f}   (goal <= 1.15)")
    print_trainers(raw2, workers)
    print_export()
    from optimizers.library.bench import print_steering  # issue 48's steering controller

    print_steering()
    e = engine_rates(trials, workers)
    if e is None:
        print("\nMuJoCo twin: not measured (the mujoco package is not installed)")
        return
    pb, mj = e["PyBullet, process pool"], e["MuJoCo, process pool"]
    batched = e[f"MuJoCo, mujoco.rollout, {workers} threads"]
    print(f"\nthe MuJoCo twin: the same GA trials ({trials} x 20 s), simulated s per wall s")
    for name, rate in e.items():
        print(f"{name:34s} {rate:10.1f}")
    print("ratios")
    print(f"  MuJoCo pool / PyBullet pool          {mj / pb:6.3f}")
    print(f"  mujoco.rollout threads / MuJoCo pool {batched / mj:6.3f}")
    from humanoid_crawl_env.muscle_bench import print_muscles

    print_muscles(seconds, repeats)
    print_cross_engine(workers, repeats)
