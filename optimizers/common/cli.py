"""``humanoid-crawl``: list optimisers, describe one, run one, compare several, replay a gait, plot
runs, summarise a comparison, benchmark.

Every option can also come from a TOML file (``--config FILE``) whose keys are the long
option names with underscores (flags given on the command line win), e.g.::

    optimizers = ["ga:integral", "cma", "ppo"]
    seeds = 3
    budget = "quick"
    problem = "robust"
    fitness = "efficiency"
    [env_kwargs]
    friction = 0.8
    [options.cma]
    population_size = 100
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import tomllib
import traceback
from pathlib import Path
from typing import Any

from .contract import registry
from .contract.plugin import AskTellOptimizer, PluginError, config_fields
from .contract.problem import (BUDGET_PRESETS, DIVERGED_FITNESS, ENGINE_AGGREGATES, FITNESSES, PROBLEM_PRESETS, Budget,
                               Problem)
from .running.runner import RunFailed
from .storage.run_files import LIMITS, printable, read_final, read_text
from .trials.robustness import DEFAULT_SUITE_EPISODES

EPILOG = """examples:
  humanoid-crawl list
  humanoid-crawl describe ga
  humanoid-crawl run ga --budget smoke
  humanoid-crawl run ga:annealed --budget quick --seed 0 --out results/ga
  humanoid-crawl compare ga cma ppo --budget quick --seeds 3 --out results/compare
  humanoid-crawl replay results/compare/ga-seed0/best.json --gif gait.gif
  humanoid-crawl replay results/compare/ga-seed0/best.json --env-kw terrain=rough --strip rough.png
  humanoid-crawl export results/compare/ga-seed0/best.json --out gait.glb --out gait.bvh   (a looping clip)
  humanoid-crawl plot results/compare/*-seed* --out curves.png
  humanoid-crawl compare ga:integral cma ppo --problem robust --budget quick --seeds 3
  humanoid-crawl summary results/compare      (the table of the runs finished so far)
  humanoid-crawl report results/compare       (report.html: table, intervals, curves, gaits in one file)
  humanoid-crawl evaluate results/compare     (the final evaluation and robustness suite, run again)
  humanoid-crawl transfer results/compare --engine mujoco   (each best replayed in the other engine)
  humanoid-crawl sweep cma --grid sigma0=[0.3,0.15,0.6] --budget 6000 --seeds 2   (the tuning rule)
  humanoid-crawl library evolve --out library.json --budget smoke   (one gait per command: forwards, turn, ...)
  humanoid-crawl courses library.json --engine both   (a library or a navigation run on the held-out courses)
budgets (simulated seconds): """ + ", ".join(f"{k}={v:g}" for k, v in BUDGET_PRESETS.items())


def _key_value(text: str) -> tuple[str, Any]:
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        return key, value


def _add_problem_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("problem and budget (the same for every optimiser)")
    g.add_argument("--problem", choices=tuple(PROBLEM_PRESETS),
                   help="paper (default: flat, deterministic, §2.3), robust (start noise, rough ground, a "
                        "friction range, pushes, ground contacts in the observation; 3 scenarios per "
                        "evaluation, §4) or cross-engine (the robust worlds, each in PyBullet and in the MuJoCo "
                        "twin: 2 worlds x 2 engines per evaluation)")
    g.add_argument("--env", help="the environment id (default HumanoidCrawl-v0, the paper's); "
                                 "HumanoidCrawlNavigate-v0 follows a course of waypoints drawn per seed "
                                 "(docs/navigation.md; its fitness course_progress)")
    g.add_argument("--scenarios", type=int, help="K: trials per evaluation, fitness their mean (default: the "
                                                 "problem's, 1 for paper)")
    g.add_argument("--engine-aggregate", choices=ENGINE_AGGREGATES,
                   help="cross-engine: the fitness from the engines' mean fitnesses, their mean (default) or "
                        "the worse engine's")
    g.add_argument("--budget", help=f"simulated seconds per run, or a preset: {', '.join(BUDGET_PRESETS)} "
                                    "(default quick)")
    g.add_argument("--fitness", choices=FITNESSES,
                   help="paper §2.4 (default: what the presets are meant for, e.g. ga:distance, else efficiency); "
                        "safe_efficiency charges injury (§4); forwards, backwards, sideways_left/right, "
                        "turn_left/right score a commanded motion in the body's frame (docs/navigation.md)")
    g.add_argument("--episode-seconds", type=float, help="simulated seconds per trial (default 20, §2.3)")
    g.add_argument("--env-kw", action="append", type=_key_value, default=[], metavar="KEY=VALUE",
                   help="environment keyword, e.g. friction=0.5 (repeatable)")
    g = p.add_argument_group("where trials run")
    g.add_argument("--evaluator", choices=("serial", "process", "ray"), help="default process")
    g.add_argument("--workers", type=int, help="worker processes / Ray actors (default: one per core)")
    g.add_argument("--ray-address", help="join this Ray cluster (implies --evaluator ray); default: a local Ray")
    p.add_argument("--option", action="append", type=_key_value, default=[], metavar="KEY=VALUE",
                   help="optimiser config field, e.g. population_size=50 (repeatable; for compare: "
                        "ENTRY.KEY=VALUE, e.g. cma.population_size=100)")
    p.add_argument("--config", type=Path, help="TOML file of options (flags win)")
    p.add_argument("--no-progress", action="store_true", help="no progress bars (none either when stderr is not "
                                                               "a terminal)")
    p.add_argument("--trust-checkpoint", action="store_true",
                   help="resume from a checkpoint that this user's key did not sign (one you made on another "
                        "machine): it is a pickle, and unpickling runs code")


def _add_concurrent_runs(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--concurrent-runs", metavar="N",
                   help=f"run {what} N at a time, each in a process of its own with cores/N workers (default 1: one "
                        f"after another); for runs that use one core each (SAC, PPO), results identical")


def _concurrent_runs(settings: dict[str, Any]) -> int:
    """``--concurrent-runs`` (a string from the command line, an integer from TOML), checked."""
    from .running.concurrent import check_concurrent_runs

    value = settings.get("concurrent_runs", 1)
    if isinstance(value, str):
        try:
            value = int(value)
        except ValueError:
            pass
    return check_concurrent_runs(value, "--concurrent-runs")


def _add_allow_env_id(p: argparse.ArgumentParser) -> None:
    p.add_argument("--allow-env-id", action="append", default=[], metavar="ID",
                   help="load files naming this env id (default: only HumanoidCrawl-v0; an id module:Name "
                        "imports module)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="humanoid-crawl", formatter_class=argparse.RawDescriptionHelpFormatter, epilog=EPILOG,
        description="Evolve and compare locomotion controllers for the HumanoidCrawl-v0 humanoid "
                    "(Rosen 2008) on one environment, one budget, one final evaluation.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    sub.add_parser("list", help="optimisers by name, with one-line descriptions (a broken plugin: its reason)")

    p = sub.add_parser("describe", help="an optimiser's description, presets and every config field")
    p.add_argument("optimizer", help="a name from `list`")

    p = sub.add_parser("run", help="one optimiser, one seed, into a run folder (resumes if interrupted)")
    p.add_argument("optimizer", help="name, optionally with a preset: ga, ga:annealed, cma, ppo, ...")
    p.add_argument("--seed", type=int, help="default 0")
    p.add_argument("--out", type=Path, help="run folder (default results/<optimizer>-seed<seed>)")
    _add_problem_options(p)

    p = sub.add_parser("compare", help="several optimisers x seeds; final evaluation, table, plot")
    p.add_argument("optimizers", nargs="*", help="names, optionally with presets (or `optimizers` in --config)")
    p.add_argument("--seeds", type=int, help="number of seeds, 0 .. N-1 (default 3)")
    p.add_argument("--out", type=Path, help="output folder (default results/compare)")
    p.add_argument("--final-episodes", type=int,
                   help="trials of the problem per final evaluation (default 1 if deterministic, else 10)")
    p.add_argument("--suite-episodes", type=int,
                   help="episodes per robustness condition that draws from its seed (default 10; 1 on --budget smoke)")
    _add_concurrent_runs(p, "runs")
    _add_problem_options(p)

    p = sub.add_parser("sweep", help="the tuning rule: one optimiser x a small grid of its options x seeds "
                                     "100.., charged, the best setting chosen by its median final fitness")
    p.add_argument("optimizer", help="name, optionally with a preset: ga:integral, cma, ppo, ...")
    p.add_argument("--grid", action="append", type=_key_value, default=[], metavar="KEY=[V1,V2,...]",
                   help="an option and its values, the default first (repeatable: every combination runs)")
    p.add_argument("--extend", action="append", type=_key_value, default=[], metavar="KEY=[LOW,HIGH]",
                   help="while KEY's chosen value is the largest (smallest) tried, add its double (half) and run "
                        "it, up to the bounds LOW and HIGH (repeatable; docs/fairness.md)")
    p.add_argument("--coordinate", action="store_true",
                   help="tune the --grid knobs one at a time, in their order, each from the one before's choice "
                        "(default: every combination)")
    p.add_argument("--seeds", type=int, help="seeds per setting, 100 .. 100+N-1 (default 2)")
    p.add_argument("--out", type=Path, help="output folder (default results/sweep-<optimizer>)")
    p.add_argument("--suite-episodes", type=int, help="episodes per drawing robustness condition (default 1)")
    _add_concurrent_runs(p, "a setting's seeds")
    _add_problem_options(p)

    p = sub.add_parser("transfer", help="replay every finished run's best in another physics engine; "
                                        "fitness there and the fraction kept")
    p.add_argument("folder", type=Path, help="a compare --out folder, or one run folder")
    p.add_argument("--engine", default="mujoco", help="the engine to replay in (default mujoco)")
    p.add_argument("--evaluator", choices=("serial", "process"), default="serial", help="default serial")
    p.add_argument("--workers", type=int, help="worker processes (default: one per core)")
    p.add_argument("--suite-episodes", type=int, help="also run the robustness suite there, with this many episodes "
                                                      "per drawing condition (default: the final trials only)")
    _add_allow_env_id(p)

    p = sub.add_parser("evaluate", help="run the final evaluation and robustness suite again on finished runs")
    p.add_argument("folder", type=Path, help="a compare --out folder, or one run folder")
    p.add_argument("--final-episodes", type=int,
                   help="trials of the problem per final evaluation (default 1 if deterministic, else 10)")
    p.add_argument("--suite-episodes", type=int,
                   help="episodes per robustness condition that draws from its seed (default 10)")
    p.add_argument("--evaluator", choices=("serial", "process", "ray"), help="default process")
    p.add_argument("--workers", type=int, help="worker processes / Ray actors (default: one per core)")
    p.add_argument("--ray-address", help="join this Ray cluster (implies --evaluator ray)")
    _add_allow_env_id(p)

    p = sub.add_parser("replay", help="play a saved controller: GUI, or --gif / --mp4")
    p.add_argument("controller", type=Path, help="a best.json")
    p.add_argument("--gif", type=Path, help="write an animated GIF instead of opening the GUI")
    p.add_argument("--mp4", type=Path, help="write an MP4 instead of opening the GUI")
    p.add_argument("--fps", type=int, default=15, help="frames per second of the GIF/MP4 (default 15)")
    p.add_argument("--strip", type=Path, help="write a PNG of frames side by side (a gait at a glance), alone or with --gif/--mp4")
    p.add_argument("--strip-frames", type=int, default=6, help="frames in the strip, start to end (default 6)")
    p.add_argument("--seed", type=int, default=0,
                   help="the trial's reset seed: on a varied world it draws the start and the ground (default 0)")
    p.add_argument("--env-kw", action="append", type=_key_value, default=[], metavar="KEY=VALUE",
                   help="environment keyword over the file's own, e.g. terrain=rough: the gait on another world "
                        "(repeatable)")
    p.add_argument("--nominal", action="store_true",
                   help="on the problem's nominal world (the suite's: no start noise, rough ground, friction range "
                        "or pushes), before any --env-kw")
    _add_allow_env_id(p)

    p = sub.add_parser("export", help="a saved controller's gait as a looping clip for animation tools: BVH, "
                                      "glTF or GLB (docs/export.md)")
    p.add_argument("controller", type=Path, help="a best.json")
    p.add_argument("--format", choices=("bvh", "gltf", "glb"),
                   help="the files' format (default: each file's own, by its suffix .bvh, .gltf or .glb)")
    p.add_argument("--out", type=Path, action="append", required=True,
                   help="a file to write; its suffix must be its format's (repeatable: one trial, several files)")
    p.add_argument("--fps", type=float, default=60.0, help="frames per second of the clip (default 60)")
    p.add_argument("--in-place", action="store_true",
                   help="take the root's horizontal travel out: the body crawls on the spot (default: kept)")
    p.add_argument("--bvh-exact-channels", action="store_true",
                   help="BVH: a hinge has one rotation channel and a hinge-2 two, nothing more (default: each joint "
                        "also lists its other axes, always 0, as Blender's importer needs three)")
    p.add_argument("--seed", type=int, default=0, help="the trial's reset seed (default 0)")
    p.add_argument("--env-kw", action="append", type=_key_value, default=[], metavar="KEY=VALUE",
                   help="environment keyword over the file's own, e.g. engine=mujoco (repeatable)")
    _add_allow_env_id(p)

    p = sub.add_parser("plot", help="fitness curves of run folders (median and IQR band an optimiser)")
    p.add_argument("runs", nargs="+", type=Path, help="run folders")
    p.add_argument("--out", type=Path, default=Path("curves.png"))
    p.add_argument("--log-x", action="store_true", help="simulated seconds on a log axis (default: linear)")
    p.add_argument("--log-y", action="store_true", help="fitness on a log axis (default: linear)")
    p.add_argument("--table", type=Path, metavar="MD",
                   help="also write who leads at which sample budget: each optimiser's median best so far "
                        "[IQR] at the --at budgets, as Markdown (docs/comparing.md)")
    p.add_argument("--at", type=float, nargs="+", metavar="SIM_S",
                   help="the table's sample budgets, simulated s (default: 0.1, 0.25, 0.5, 0.75 and 1 times the "
                        "runs' budget); drawn as dotted lines with --table")

    p = sub.add_parser("summary", help="table and plot of a compare folder's finished runs, running nothing")
    p.add_argument("folder", type=Path, help="a compare --out folder")
    _add_allow_env_id(p)

    p = sub.add_parser("report", help="report.html of a compare folder (table, intervals, curves, gaits); runs no "
                                      "optimiser (only a missing final evaluation, and the gait replays)")
    p.add_argument("folder", type=Path, help="a compare --out folder")
    _add_allow_env_id(p)

    p = sub.add_parser("bench", help="speed: env vs raw physics, evaluators, GA")
    p.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per env timing")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--trials", type=int, default=24, help="trials of 20 s per evaluator timing")
    p.add_argument("--only", choices=["env", "ppo", "sac", "export", "steering", "muscles", "cross-engine"],
                   default=None,
                   help="one section alone: env, the environments' steps (the navigation env's beside "
                        "HumanoidCrawl-v0's); ppo, PPO training beside the raw physics of 2 processes (about 6 min); "
                        "sac, SB3's SAC and its compiled update beside it; export, exporting a 20 s gait in each "
                        "format; steering, the gait library's steering controller against a physics step; muscles, "
                        "the MuJoCo muscle body against its torque motors; cross-engine, the cross-engine "
                        "problem's PyBullet and MuJoCo halves on one pool, the MuJoCo half against a MuJoCo-only pool")

    from optimizers.library.cli import add_parser as add_library_parser  # issue 48's gait library
    from optimizers.library.courses_cli import add_parser as add_courses_parser  # and its held-out courses

    add_library_parser(sub, _key_value)
    add_courses_parser(sub)
    return parser


def _settings(args: argparse.Namespace) -> dict[str, Any]:
    """TOML values overlaid by the flags that were given."""
    settings: dict[str, Any] = {}
    if getattr(args, "config", None):
        try:
            settings = tomllib.loads(read_text(args.config, LIMITS["config.toml"], follow=True))
        except FileNotFoundError:
            raise ValueError(f"config file not found: {args.config}") from None
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
            raise ValueError(f"config file {args.config} is not valid TOML: {e}") from None
        _check_toml(settings, args.config)
    for key in ("budget", "fitness", "episode_seconds", "evaluator", "workers", "ray_address", "seeds",
                "out", "final_episodes", "seed", "problem", "scenarios", "suite_episodes", "engine_aggregate", "env",
                "concurrent_runs"):
        value = getattr(args, key, None)
        if value is not None:
            settings[key] = value
    if getattr(args, "optimizers", None):
        settings["optimizers"] = args.optimizers
    settings["env_kwargs"] = {**settings.get("env_kwargs", {}), **dict(args.env_kw)}
    return settings


MAX_SEEDS = 1000
"""The most seeds a comparison or sweep runs per optimiser or setting (its runs are planned and
their folders checked before the first starts)."""

TOML_KEYS: dict[str, tuple[type, ...]] = {
    "optimizers": (list,), "seeds": (int,), "seed": (int,), "budget": (str, int, float), "fitness": (str,),
    "episode_seconds": (int, float), "evaluator": (str,), "workers": (int,), "ray_address": (str,),
    "out": (str,), "final_episodes": (int,), "env_kwargs": (dict,), "options": (dict,),
    "problem": (str,), "scenarios": (int,), "suite_episodes": (int,), "engine_aggregate": (str,), "env": (str,),
    "concurrent_runs": (int,),
}
"""The keys a --config file may hold, and the TOML types of each."""


def _check_toml(settings: dict[str, Any], path: Path) -> None:
    """Unknown keys and values of the wrong type are refused, in one line each (never ignored)."""
    unknown = sorted(set(settings) - set(TOML_KEYS))
    if unknown:
        raise ValueError(f"config file {path}: unknown key(s) {unknown}; accepted: {sorted(TOML_KEYS)}")
    for key, value in settings.items():
        types = TOML_KEYS[key]
        if isinstance(value, bool) or not isinstance(value, types):
            names = " or ".join({list: "an array", int: "an integer", float: "a number", str: "a string",
                                 dict: "a table"}[t] for t in types)
            raise ValueError(f"config file {path}: {key} must be {names}; got {value!r}")
    if "optimizers" in settings and not all(isinstance(e, str) for e in settings["optimizers"]):
        raise ValueError(f"config file {path}: optimizers must be an array of strings; got {settings['optimizers']!r}")
    for entry, values in settings.get("options", {}).items():
        if not isinstance(values, dict):
            raise ValueError(f"config file {path}: [options.{entry}] must be a table of config fields; got {values!r}")


def _problem(settings: dict[str, Any], entries: list[str]) -> Problem:
    """The problem; without --fitness, the one the entries' presets are meant for (ga:distance), else efficiency."""
    fitness = settings.get("fitness")
    if fitness is None:
        from .running.runner import parse_entry

        wanted = {registry.get(n).PRESET_FITNESS.get(p) for n, p in map(parse_entry, entries)}
        wanted.discard(None)
        fitness = wanted.pop() if len(wanted) == 1 else "efficiency"
    overrides: dict[str, Any] = {"env_kwargs": settings["env_kwargs"], "fitness": fitness,
                                 "episode_seconds": float(settings.get("episode_seconds", 20.0))}
    for key in ("scenarios", "engine_aggregate"):
        if key in settings:
            overrides[key] = settings[key]
    if "env" in settings:
        overrides["env_id"] = settings["env"]
    return Problem.preset(settings.get("problem", "paper"), **overrides)


def _evaluator(settings: dict[str, Any]) -> dict[str, Any]:
    kind = settings.get("evaluator", "ray" if settings.get("ray_address") else "process")
    return {"evaluator": kind, "workers": settings.get("workers"), "ray_address": settings.get("ray_address")}


def say(text: str, end: str = "\n", file: Any = None) -> None:
    """Print ``text`` with every control character but its newlines escaped
    (:func:`.run_files.printable`): names and labels from a folder a user was sent never reach
    the terminal raw (no escape sequence sets a title, clears the screen or hides text)."""
    print("\n".join(printable(line) for line in text.split("\n")), end=end, file=file or sys.stdout)


def _progress(args: argparse.Namespace) -> bool:
    """Progress bars: unless --no-progress, and only on a terminal (piped to a log, tqdm's carriage
    returns and cursor escapes would fill it)."""
    return not args.no_progress and sys.stderr.isatty()


def _diverged_note(measures: dict[str, Any]) -> str:
    """``measures``' count of diverged trials, as a clause (none: "")."""
    n = measures.get("diverged") or 0
    return f"; {n} trial(s) DIVERGED (physics blew up; scored {DIVERGED_FITNESS:g})" if n else ""


def cmd_list(args: argparse.Namespace) -> int:
    entries = registry.entries()
    width = max(map(len, entries))
    for name, entry in entries.items():
        try:
            cls = registry.get(name)
            line = registry.describe(name)
            if cls.PRESETS:
                line += f"  [presets: {', '.join(sorted(cls.PRESETS))}]"
            if entry.origin != "built-in":
                line += f"  ({entry.origin})"
            if entry.ignored:
                line += f"  [also claimed by {', '.join(entry.ignored)}: ignored, a built-in name stays built-in]"
        except (PluginError, ImportError, ValueError) as e:
            line = f"BROKEN: {e}"
        print(f"{name:{width}s}  {line}")
    return 0


def cmd_describe(args: argparse.Namespace) -> int:
    cls = registry.get(args.optimizer)
    entry = registry.entries()[args.optimizer]
    shape = "ask/tell optimiser" if issubclass(cls, AskTellOptimizer) else "trainer"
    print(f"{args.optimizer}: {cls.description.strip()}")
    print(f"  {shape}, {entry.source} ({entry.origin})")
    if cls.PRESETS:
        print("presets (NAME:PRESET):")
        for preset, overrides in sorted(cls.PRESETS.items()):
            fitness = cls.PRESET_FITNESS.get(preset)
            print(f"  {preset:14s} {overrides}" + (f"  [fitness {fitness}]" if fitness else ""))
    if cls.SMOKE_OPTIONS:
        print(f"smoke options (applied on --budget smoke): {cls.SMOKE_OPTIONS}")
    print(f"options ({cls.Config.__name__}; --option KEY=VALUE):")
    for f in config_fields(cls.Config):
        print(f"  {f.name}: {f.type} = {f.default}")
        for line in f.doc.splitlines():
            print(f"      {line}")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from .running.runner import run

    s = _settings(args)
    seed = int(s.get("seed", 0))
    out = Path(s.get("out") or f"results/{args.optimizer.replace(':', '-')}-seed{seed}")
    options = {**s.get("options", {}).get(args.optimizer, {}), **dict(args.option)}
    budget = Budget.parse(s.get("budget", "quick"))
    _say_smoke(budget, [args.optimizer])
    problem = _problem(s, [args.optimizer])
    try:
        result = run(args.optimizer, problem, budget, seed, out,
                     options=options, progress=_progress(args), trust_checkpoint=args.trust_checkpoint,
                     **_evaluator(s))
    except RunFailed:
        return 1  # the run said why, in one line, and left failed.txt
    best = result.best or {}
    energy = f"{best.get('energy', float('nan')):.0f} {problem.energy_unit}"
    print(f"{result.label} seed {seed}: best {best.get('fitness', float('nan')):.4g} "
          f"(distance {best.get('distance', float('nan')):.3f} m, energy {energy}) "
          f"after {result.sim_seconds_used:.0f} sim s, {result.wall_seconds:.0f} s wall; files in {out}")
    for line in _unspent([result], budget):
        say(line)
    return 0


UNSPENT_SHOWN = 0.01
"""A run that left more than this fraction of its budget unspent is named after the table."""


def _unspent(results: list[Any], budget: Budget) -> list[str]:
    """A line for each finished run that spent noticeably less than its budget: its next
    generation (or update) would have overspent it, so it stopped early."""
    return [f"note: {r.run_dir.name} spent {r.sim_seconds_used:,.0f} of its {budget.sim_seconds:,.0f} sim s: its "
            f"next generation would have overspent the budget (runs are compared at the budget, each spends what "
            f"fits)" for r in results
            if r.status == "done" and r.sim_seconds_used < (1 - UNSPENT_SHOWN) * budget.sim_seconds]


def _say_smoke(budget: Budget, entries: list[str]) -> None:
    """On the smoke budget, say which options each optimiser runs with."""
    if not budget.smoke:
        return
    from .running.runner import parse_entry

    for entry in dict.fromkeys(parse_entry(e)[0] for e in entries):
        smoke = registry.get(entry).SMOKE_OPTIONS
        print(f"smoke budget ({budget.sim_seconds:g} sim s): {entry} runs with its SMOKE_OPTIONS {smoke or '{}'}",
              file=sys.stderr)


def cmd_compare(args: argparse.Namespace) -> int:
    from .running.comparison import compare

    s = _settings(args)
    entries = s.get("optimizers") or []
    if not entries:
        raise ValueError("name at least one optimizer (e.g. `compare ga cma ppo`); see `humanoid-crawl list`")
    options: dict[str, dict[str, Any]] = {k: dict(v) for k, v in s.get("options", {}).items()}
    for key, value in args.option:
        entry, dot, field = key.rpartition(".")
        if not dot:
            raise ValueError(f"compare options name their optimizer: ENTRY.KEY=VALUE, got {key!r}")
        options.setdefault(entry, {})[field] = value
    unknown = sorted(set(options) - set(entries))
    if unknown:
        raise ValueError(f"options given for {unknown}, which are not compared ({entries})")
    seeds = int(s.get("seeds", 3))
    if not 1 <= seeds <= MAX_SEEDS:
        raise ValueError(f"--seeds must be in 1..{MAX_SEEDS} (seeds 0 .. N-1 of every optimiser); got {seeds}")
    out = Path(s.get("out") or "results/compare")
    budget = Budget.parse(s.get("budget", "quick"))
    concurrent_runs = _concurrent_runs(s)
    _say_smoke(budget, entries)
    comparison = compare(entries, _problem(s, entries), budget, list(range(seeds)), out,
                         options=options, final_episodes=s.get("final_episodes"),
                         suite_episodes=s.get("suite_episodes"), concurrent_runs=concurrent_runs,
                         progress=_progress(args), trust_checkpoint=args.trust_checkpoint, **_evaluator(s))
    say(comparison.summary, end="")
    say(f"table: {out / 'summary.md'} and .csv; curves: {out / 'curves.png'}; report: {out / 'report.html'}; "
        f"runs in {out}/")
    for line in _unspent(comparison.runs, budget):
        say(line)
    if comparison.failed:
        names = ", ".join(r.run_dir.name for r in comparison.failed)
        print(f"humanoid-crawl: {len(comparison.failed)} run(s) failed: {names} (see failed.txt in each)",
              file=sys.stderr)
        return 1
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from .running.sweep import SWEEP_SUITE_EPISODES, sweep

    s = _settings(args)
    options = {**s.get("options", {}).get(args.optimizer, {}), **dict(args.option)}
    grid = dict(args.grid)
    out = Path(s.get("out") or f"results/sweep-{args.optimizer.replace(':', '-')}")
    budget = Budget.parse(s.get("budget", "quick"))
    concurrent_runs = _concurrent_runs(s)
    _say_smoke(budget, [args.optimizer])
    seeds = int(s.get("seeds", 2))
    if not 1 <= seeds <= MAX_SEEDS:
        raise ValueError(f"--seeds must be in 1..{MAX_SEEDS} (seeds 100 .. 100+N-1 of every setting); got {seeds}")
    result = sweep(args.optimizer, grid, _problem(s, [args.optimizer]), budget, seeds, out,
                   base_options=options, extend=dict(args.extend), coordinate=args.coordinate,
                   concurrent_runs=concurrent_runs,
                   progress=_progress(args), trust_checkpoint=args.trust_checkpoint,
                   suite_episodes=s.get("suite_episodes", SWEEP_SUITE_EPISODES), **_evaluator(s))
    say(read_text(out / "sweep.md"), end="")
    say(f"sweep: {out / 'sweep.md'} and .json; each setting's comparison in {out}/NN-.../")
    return 0 if result.chosen is not None and not any(r["failed"] for r in result.rows) else 1


def cmd_replay(args: argparse.Namespace) -> int:
    from .gaits.replay import replay

    if args.gif is not None and args.mp4 is not None:
        raise ValueError("choose one of --gif and --mp4 (--strip may go with either)")
    outputs = [str(x) for x in (args.gif, args.mp4, args.strip) if x is not None]
    measures = replay(args.controller, gif=args.gif, mp4=args.mp4, fps=args.fps, strip=args.strip,
                      strip_frames=args.strip_frames, allow_env_ids=tuple(args.allow_env_id), seed=args.seed,
                      env_kwargs=dict(args.env_kw), follow=True, nominal=args.nominal)
    for line in measures.get("sensors", []):  # a closed-loop graph: what it reads and where it sends it
        say(line)
    if "diverged" in measures:
        say(f"humanoid-crawl: the trial DIVERGED at t = {measures['time']:.2f} s ({measures['diverged']}): "
            f"no distance or efficiency is reported" + (f"; wrote {' and '.join(outputs)}" if outputs else ""),
            file=sys.stderr)
        return 1
    unit = measures.get("energy_unit", "N·m·s")
    say(f"distance {measures['distance']:.3f} m, energy {measures['energy']:.0f} {unit}, "
          f"efficiency {measures['efficiency']:.4g} m/({unit})" + (f"; wrote {' and '.join(outputs)}" if outputs else ""))
    fitness = measures.get("fitness")
    if fitness not in (None, "distance", "efficiency") and fitness in measures:  # a directed (or injury-penalised)
        progress = "rad" if fitness.startswith("turn_") else "m"                 # objective: its own score
        signed = [f"{label} {measures[key]:+.3f} {u}" for key, label, u in (
            ("yaw_change", "yaw change", "rad"), ("body_forward", "body forward", "m"), ("body_left", "body left", "m"))
            if key in measures]
        say(f"fitness {fitness} {measures[fitness]:.4g} {progress}/({unit})" + (f"; {', '.join(signed)}" if signed else ""))
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    from .gaits.export import export_gaits, format_of

    outputs = [(format_of(out, args.format), out) for out in args.out]
    done = export_gaits(args.controller, outputs, fps=args.fps, in_place=args.in_place, seed=args.seed,
                        env_kwargs=dict(args.env_kw), allow_env_ids=tuple(args.allow_env_id),
                        bvh_exact_channels=args.bvh_exact_channels)
    first = done[0]
    say(f"{first.loop.note}; {'in place' if args.in_place else 'root motion kept'}; {first.motion.frames} frames "
        f"at {first.motion.fps:g} fps ({first.provenance['engine']}); wrote {' and '.join(str(e.path) for e in done)}")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from .reporting.report import plot_curves

    missing = [str(r) for r in args.runs if not (r / "curve.jsonl").exists()]
    if missing:
        raise ValueError(f"not run folders (no curve.jsonl): {', '.join(missing)}")
    marks: list[float] = []
    if args.table:
        from .reporting.sample_budgets import default_budgets, leaders_markdown

        marks = list(args.at) if args.at else default_budgets(args.runs)
        table = leaders_markdown(args.runs, marks)
    elif args.at:
        raise ValueError("--at gives the budgets of --table's table; give --table MD too")
    problems = _problems_of_runs(args.runs)
    if len(problems) > 1:  # a deliberate look (robust against flat training, say) stays possible
        first, *others = problems.items()
        say(f"humanoid-crawl: warning: these runs are of {len(problems)} different problems, so their fitness "
            f"axes differ: {first[1][0]} and {others[0][1][0]} differ in {_differs(first[0], others[0][0])}",
            file=sys.stderr)
    plot_curves(args.runs, args.out, log_x=args.log_x, marks=marks, log_y=args.log_y)
    print(f"wrote {args.out}")
    if args.table:
        from .storage.results import write_text

        write_text(args.table, table)
        print(f"wrote {args.table}")
    return 0


def _problems_of_runs(runs: list[Path]) -> dict[str, list[Path]]:
    """The run folders by the problem their ``run.json`` records (as canonical JSON), in order."""
    from .storage.run_files import read_run_spec

    out: dict[str, list[Path]] = {}
    for run in runs:
        out.setdefault(json.dumps(read_run_spec(run).get("problem"), sort_keys=True), []).append(run)
    return out


def _differs(a: str, b: str) -> str:
    """The fields (env keywords by name) in which two canonical problem records differ."""
    x, y = json.loads(a) or {}, json.loads(b) or {}
    fields = [k for k in sorted(set(x) | set(y)) if k != "env_kwargs" and x.get(k) != y.get(k)]
    kx, ky = x.get("env_kwargs") or {}, y.get("env_kwargs") or {}
    fields += [f"env_kwargs.{k}" for k in sorted(set(kx) | set(ky)) if kx.get(k) != ky.get(k)]
    return ", ".join(fields)


def cmd_summary(args: argparse.Namespace) -> int:
    from .running.comparison import summarize

    comparison, unfinished = summarize(args.folder, tuple(args.allow_env_id))
    out = comparison.out_dir
    for note in comparison.notes:
        say(f"humanoid-crawl: {note}", file=sys.stderr)
    say(comparison.summary, end="")
    say(f"table: {out / 'summary.md'} and .csv; curves: {out / 'curves.png'}; report: {out / 'report.html'}")
    if unfinished:
        say(f"left out, not finished: {', '.join(map(printable, unfinished))}")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from .running.comparison import summarize

    comparison, unfinished = summarize(args.folder, tuple(args.allow_env_id))
    for note in comparison.notes:
        say(f"humanoid-crawl: {note}", file=sys.stderr)
    say(f"wrote {comparison.out_dir / 'report.html'}")
    if unfinished:
        say(f"left out, not finished: {', '.join(map(printable, unfinished))}")
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    from .running.comparison import evaluate_runs

    kind = args.evaluator or ("ray" if args.ray_address else "process")
    done, errors, summary = evaluate_runs(
        args.folder, evaluator=kind, workers=args.workers, ray_address=args.ray_address,
        final_episodes=args.final_episodes, allow_env_ids=tuple(args.allow_env_id),
        suite_episodes=DEFAULT_SUITE_EPISODES if args.suite_episodes is None else args.suite_episodes)
    say(summary, end="")  # the table this evaluation computed, never a summary.md found in the folder
    for run_dir in done:
        final = read_final(run_dir)
        say(f"{run_dir.name}: fitness {final['fitness']:.4g}, robust {final['robust_fitness']:.4g}, "
            f"retention {final['retention']:.2f}" + _diverged_note(final) + f"; wrote {run_dir / 'final.json'}")
    for name, error in errors.items():
        say(f"humanoid-crawl: {name}: {error}", file=sys.stderr)
    return 1 if errors else 0


def cmd_transfer(args: argparse.Namespace) -> int:
    from .running.transfer import transfer_folder

    done, errors = transfer_folder(args.folder, args.engine, args.evaluator, args.workers, tuple(args.allow_env_id),
                                   args.suite_episodes)
    for name, t in done.items():
        say(f"{name}: fitness {t['source_fitness']:.4g} in {t['trained_in']}, {t['fitness']:.4g} in {args.engine} "
            f"(kept {t['kept']:.2f}" + (f", robust kept {t['robust_kept']:.2f})" if "robust_kept" in t else ")")
            + _diverged_note(t))
    if not (args.folder / "run.json").exists():
        say(f"table: {args.folder / 'transfer.md'}; the summary and report show it")
    for name, error in errors.items():
        say(f"humanoid-crawl: {name}: {error}", file=sys.stderr)
    return 1 if errors else 0


def cmd_library(args: argparse.Namespace) -> int:
    from optimizers.library.cli import cmd_library as library

    return library(args)


def cmd_courses(args: argparse.Namespace) -> int:
    from optimizers.library.courses_cli import cmd_courses as courses

    return courses(args)


def cmd_bench(args: argparse.Namespace) -> int:
    from humanoid_crawl_env.bench import check_settings

    from .running.benchmark import main as bench_main

    check_settings(args.seconds, args.repeats)  # before any timing starts
    bench_main(seconds=args.seconds, repeats=args.repeats, trials=args.trials, only=args.only)
    return 0


COMMANDS = {"list": cmd_list, "describe": cmd_describe, "run": cmd_run, "compare": cmd_compare, "replay": cmd_replay,
            "export": cmd_export, "plot": cmd_plot, "summary": cmd_summary, "report": cmd_report, "sweep": cmd_sweep, "transfer": cmd_transfer, "evaluate": cmd_evaluate, "bench": cmd_bench,
            "library": cmd_library, "courses": cmd_courses}


class _Stopped(KeyboardInterrupt):
    """SIGTERM or SIGHUP, handled as SIGINT is: evaluators closed, the resume line, 128 + signal."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _stop(signum: int, frame: Any) -> None:
    raise _Stopped(signum)


def stop_signals_as_interrupts() -> dict[int, Any]:
    """Handle SIGTERM and SIGHUP as SIGINT (a :class:`KeyboardInterrupt`, whose ``signum`` says
    which), so that a stopped run closes its evaluators as on Ctrl-C; returns the handlers
    replaced, for :func:`restore_signals`. nohup's ignored SIGHUP stays ignored."""
    previous = {}
    for sig in (signal.SIGTERM, signal.SIGHUP):
        if signal.getsignal(sig) is not signal.SIG_IGN:
            previous[sig] = signal.signal(sig, _stop)
    return previous


def restore_signals(previous: dict[int, Any]) -> None:
    for sig, handler in previous.items():
        signal.signal(sig, handler)


def interrupted_exit_code(e: KeyboardInterrupt) -> int:
    """128 + the signal that stopped the command, as a shell reports it."""
    return 128 + (e.signum if isinstance(e, _Stopped) else signal.SIGINT)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error (default: one line)")
    args = parser.parse_args(argv)
    previous = stop_signals_as_interrupts()
    try:
        return COMMANDS[args.command](args)
    except KeyboardInterrupt as e:
        print("humanoid-crawl: interrupted; rerun the same command to resume", file=sys.stderr)
        return interrupted_exit_code(e)
    except BaseException as e:  # every error is one line; --debug shows where it came from
        if getattr(args, "debug", False):
            traceback.print_exc()
        if isinstance(e, SystemExit):
            if e.code in (None, 0):
                return 0
            print(f"humanoid-crawl: error: stopped by SystemExit({e.code!r})", file=sys.stderr)
            return 2
        expected = isinstance(e, (ValueError, OSError, ImportError, RuntimeError, PluginError))
        message = str(e) if expected and str(e) else f"{type(e).__name__}: {e}"
        message = " ".join(message.split())  # one line, whatever the exception wrote
        say(f"humanoid-crawl: error: {message}" + ("" if expected or args.debug else " (--debug for the traceback)"),
            file=sys.stderr)
        return 2
    finally:
        restore_signals(previous)


if __name__ == "__main__":
    sys.exit(main())
