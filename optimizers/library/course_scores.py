"""A controller scored on the held-out course suite, in PyBullet and in MuJoCo (issue 48, item 5).

Two kinds of controller are scored the same way:

* a **gait library** (its JSON file) with the steering controller following the env's target
  (:func:`~.following.follow_course`);
* a **saved controller** that reads the navigation observation: a run folder or ``best.json``
  made on ``HumanoidCrawlNavigate-v0`` (a PPO policy trained on the env, its best kept as
  plain data beside ``best.json``, or a ``steering`` file), loaded as ``humanoid-crawl
  replay`` loads it, running no code (:func:`optimizers.common.load_controller`).

Each suite course (:mod:`humanoid_crawl_env.course_suite`) is played from its own reset seed
with its waypoints given, in the controller's world (its env keywords; ``engine`` set per
engine), for the env's time limit (:data:`~humanoid_crawl_env.course.COURSE_SECONDS`, 60 s) or
``seconds``: the same protocol for every controller, whatever episode length it trained on.

Per course: waypoints reached, the time the course took (s, when done), energy per metre of
the centre of mass's path (N·m·s/m), path length over straight-line length, divergence. Per
engine, summarised: the **share of waypoints reached** (over all the suite's waypoints: issue
48's goal is 80 % in PyBullet, 60 % in MuJoCo), courses done, and the medians of the
per-course measures (the time over the courses done; energy per metre over the courses with a
path). Medians, not means: one diverged or stuck course does not move them.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from humanoid_crawl_env.course_suite import COURSE_SUITE_NAME, COURSE_SUITE_SIZE, course_suite, suite_record
from optimizers.common import load_controller
from optimizers.common.contract.problem import NAVIGATE_ENV_IDS
from optimizers.common.storage.results import write_json, write_text
from optimizers.common.storage.run_files import RunFileError, read_json

from .following import CourseResult, follow_course, play_course
from .library_file import FORMAT as LIBRARY_FORMAT, GaitLibrary, load_library
from .steering import DEFAULT_HORIZON_CYCLES, START_SECONDS

SCORES_FORMAT = "humanoid-crawl course scores"
SCORES_VERSION = 1
"""The version of the scores file's layout (:func:`score_controller`'s document)."""
ENGINES = ("pybullet", "mujoco")
"""The engines a suite is scored in: the paper's and the MuJoCo twin."""


def _median(values: Sequence[float]) -> float | None:
    return statistics.median(values) if values else None


def summarise(results: Sequence[CourseResult]) -> dict[str, Any]:
    """One engine's summary of its courses (module docstring)."""
    total = sum(r.waypoints for r in results)
    reached = sum(r.reached for r in results)
    done = [r.time for r in results if r.time is not None]
    return {"courses": len(results), "waypoints": total, "waypoints_reached": reached,
            "share_reached": reached / total if total else 0.0, "courses_done": len(done),
            "median_time_s": _median(done),
            "median_energy_per_metre": _median([r.energy_per_metre for r in results
                                                if math.isfinite(r.energy_per_metre)]),
            "median_path_ratio": _median([r.path_ratio for r in results]),
            "divergences": sum(r.diverged for r in results)}


def _check_engines(engines: Sequence[str]) -> tuple[str, ...]:
    if isinstance(engines, str) or not engines or any(e not in ENGINES for e in engines) \
            or len(set(engines)) != len(engines):
        raise ValueError(f"engines must be distinct, from {', '.join(ENGINES)}; got {engines!r}")
    return tuple(engines)


def _check_seconds(seconds: float | None) -> None:
    if seconds is not None and (isinstance(seconds, bool) or not isinstance(seconds, (int, float))
                                or not 0 < seconds <= 600):
        raise ValueError(f"seconds must be a number in (0, 600] (s of a course); got {seconds!r}")


Player = Callable[[str, int, Any], CourseResult]
"""Plays one suite course: (engine, reset seed, waypoints) -> its scores."""


def _score(player: Player, engines: Sequence[str], size: int,
           progress: Callable[[str], None] | None) -> dict[str, Any]:
    out = {}
    for engine in _check_engines(engines):
        results = []
        for seed, course in course_suite(size):
            results.append(player(engine, seed, course))
            if progress is not None:
                r = results[-1]
                progress(f"{engine}: course {len(results)} of {size}, {r.reached} of {r.waypoints} reached"
                         + (" (diverged)" if r.diverged else ""))
        out[engine] = {"courses": [r.to_dict() for r in results], "summary": summarise(results)}
    return out


def score_library(library: GaitLibrary, engines: Sequence[str] = ENGINES, size: int = COURSE_SUITE_SIZE,
                  seconds: float | None = None, blend: bool = False,
                  progress: Callable[[str], None] | None = None, rule: str = "bearing",
                  horizon_cycles: int = DEFAULT_HORIZON_CYCLES) -> dict[str, Any]:
    """``library`` steered along the suite's first ``size`` courses in each of ``engines``:
    ``{engine: {"courses": [...], "summary": {...}}}`` (module docstring). ``seconds`` must be
    longer than the steering's start (:data:`~.steering.START_SECONDS`): before it nothing is steered."""
    _check_seconds(seconds)
    if seconds is not None and seconds <= START_SECONDS:
        raise ValueError(f"seconds must be longer than the steering's start, {START_SECONDS:g} s (before it the "
                         f"first gait plays unsteered, so no course could be followed); got {seconds:g}")
    return _score(lambda engine, seed, course: follow_course(library, seed, blend, {"engine": engine}, seconds,
                                                             waypoints=course, rule=rule,
                                                             horizon_cycles=horizon_cycles), engines, size, progress)


def score_saved(path: str | Path, engines: Sequence[str] = ENGINES, size: int = COURSE_SUITE_SIZE,
                seconds: float | None = None, allow_env_ids: tuple[str, ...] = (),
                progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """The controller of ``best.json`` ``path`` on the suite, as :func:`score_library`; it must
    have been made on ``HumanoidCrawlNavigate-v0`` (the only env whose observation carries the
    target), or ValueError of one line saying so."""
    _check_seconds(seconds)
    controller, problem = load_controller(path, allow_env_ids, follow=True)
    if problem.env_id not in NAVIGATE_ENV_IDS:
        raise ValueError(f"{path} was made on {problem.env_id}, not HumanoidCrawlNavigate-v0: its controller does "
                         f"not see a target, so it cannot follow a course (train it with --env "
                         f"HumanoidCrawlNavigate-v0, or score a gait library)")
    kwargs = {k: v for k, v in problem.env_kwargs.items() if k != "waypoints"}  # the suite's courses, not its own

    def player(engine: str, seed: int, course: Any) -> CourseResult:
        return play_course({**kwargs, "engine": engine}, controller.act, seed, course, seconds)[0]

    return _score(player, engines, size, progress)


def controller_kind_of(path: Path) -> str:
    """``"library"`` for a gait library file, ``"controller"`` for a run folder or ``best.json``, or
    ValueError of one line naming what ``path`` is not."""
    if path.is_dir():
        if not (path / "best.json").is_file():
            raise ValueError(f"{path} is a folder without best.json: not a run folder (give a run folder, its "
                             f"best.json, or a gait library file)")
        return "controller"
    if not path.exists():
        raise ValueError(f"not found: {path} (give a run folder, its best.json, or a gait library file)")
    try:
        doc = read_json(path, follow=True)
    except RunFileError as e:
        raise ValueError(f"{e}") from None
    if isinstance(doc, dict) and doc.get("format") == LIBRARY_FORMAT:
        return "library"
    if isinstance(doc, dict) and "schema_version" in doc:
        return "controller"
    raise ValueError(f"{path} is neither a gait library (\"format\": \"{LIBRARY_FORMAT}\") nor a controller file "
                     f"(best.json)")


def score_controller(path: str | Path, engines: Sequence[str] = ENGINES, size: int = COURSE_SUITE_SIZE,
                     seconds: float | None = None, blend: bool = False, allow_env_ids: tuple[str, ...] = (),
                     progress: Callable[[str], None] | None = None, rule: str | None = None,
                     horizon_cycles: int | None = None) -> dict[str, Any]:
    """The scores document of the library or saved controller at ``path`` on the suite:
    ``{"format", "format_version", "suite": suite_record, "controller": {"path", "kind", and what
    made it: a library's optimizer, seed, commands and budget, a best.json's controller_kind, optimizer and
    problem},
    "settings": {...}, "engines": {engine: {"courses", "summary"}}}``.

    ``blend``, ``rule`` (default ``"bearing"``) and ``horizon_cycles`` (the lookahead rule's,
    default :data:`~.steering.DEFAULT_HORIZON_CYCLES`) steer a library; a saved controller
    carries its own, so giving any of them with one is a ValueError of one line, not a setting
    silently ignored."""
    path = Path(path)
    kind = controller_kind_of(path)
    if kind == "library":
        if horizon_cycles is not None and rule != "lookahead":
            raise ValueError(f"horizon_cycles is the lookahead rule's; give it with rule 'lookahead' (got rule "
                             f"{rule or 'bearing'!r})")
        library = load_library(path)
        rule = rule or "bearing"
        horizon = DEFAULT_HORIZON_CYCLES if horizon_cycles is None else horizon_cycles
        engines_doc = score_library(library, engines, size, seconds, blend, progress, rule, horizon)
        made = {"optimizer": library.optimizer, "seed": library.seed, "commands": library.commands,
                "budget_sim_seconds": library.budget_sim_seconds}
        steering = {"blend": blend, "rule": rule, "horizon_cycles": horizon if rule == "lookahead" else None}
    else:
        given = [name for name, is_set in (("blend", blend), ("rule", rule is not None),
                                           ("horizon_cycles", horizon_cycles is not None)) if is_set]
        if given:
            raise ValueError(f"{path} is a saved controller: {', '.join(given)} steer a gait library only (a saved "
                             f"controller chooses its actions itself); drop them, or score a library")
        best = path / "best.json" if path.is_dir() else path
        engines_doc = score_saved(best, engines, size, seconds, allow_env_ids, progress)
        doc = read_json(best, follow=True)  # read and checked by score_saved's load_controller
        made = {"controller_kind": doc.get("kind"), "optimizer": doc.get("optimizer"), "problem": doc.get("problem")}
        steering = {"blend": None, "rule": None, "horizon_cycles": None}
    return {"format": SCORES_FORMAT, "format_version": SCORES_VERSION, "suite": suite_record(size),
            "controller": {"path": str(path), "kind": kind, **made},
            "settings": {"seconds": seconds, **steering},
            "engines": engines_doc}


def markdown_table(doc: dict[str, Any]) -> str:
    """The scores document's summaries as a small markdown table, one row per engine."""
    suite = doc["suite"]
    lines = [f"{doc['controller']['kind']} `{doc['controller']['path']}` on {suite['name']} "
             f"({suite['size']} courses, digest {suite['digest']})", "",
             "| engine | waypoints reached | courses done | median time s | median N·m·s/m | median path/line "
             "| divergences |", "|---|---|---|---|---|---|---|"]

    def number(value: float | None, digits: int) -> str:
        return "-" if value is None else f"{value:.{digits}f}"

    for engine, part in doc["engines"].items():
        s = part["summary"]
        lines.append(f"| {engine} | {s['waypoints_reached']} / {s['waypoints']} ({100 * s['share_reached']:.0f} %) "
                     f"| {s['courses_done']} / {s['courses']} | {number(s['median_time_s'], 1)} "
                     f"| {number(s['median_energy_per_metre'], 0)} | {number(s['median_path_ratio'], 2)} "
                     f"| {s['divergences']} |")
    return "\n".join(lines) + "\n"


def write_scores(doc: dict[str, Any], out: Path) -> Path:
    """Write the scores as JSON at ``out`` and the table beside it (``.md``), each atomically;
    returns the table's path."""
    write_json(out, doc)
    table = out.with_suffix(".md")
    write_text(table, markdown_table(doc))
    return table


def read_scores(path: str | Path) -> dict[str, Any]:
    """A scores file written by :func:`write_scores`, checked: its format, version and suite
    (ValueError of one line naming what differs: scores of another suite are not compared)."""
    try:
        doc = read_json(Path(path), follow=True)
    except FileNotFoundError:
        raise ValueError(f"course scores not found: {path}") from None
    except RunFileError as e:
        raise ValueError(f"course scores {e}") from None
    if not isinstance(doc, dict) or doc.get("format") != SCORES_FORMAT:
        raise ValueError(f"{path}: not a course scores file (no \"format\": \"{SCORES_FORMAT}\")")
    if doc.get("format_version") != SCORES_VERSION:
        raise ValueError(f"{path}: course scores format_version {doc.get('format_version')!r}; this version reads "
                         f"{SCORES_VERSION}")
    suite = doc.get("suite")
    size = suite.get("size") if isinstance(suite, dict) else None
    if not isinstance(suite, dict) or suite.get("name") != COURSE_SUITE_NAME or isinstance(size, bool) \
            or not isinstance(size, int) or not 1 <= size <= COURSE_SUITE_SIZE \
            or suite.get("digest") != suite_record(size)["digest"]:
        raise ValueError(f"{path}: scored on another course suite ({suite.get('name') if isinstance(suite, dict) else suite!r}) "
                         f"than this version's {COURSE_SUITE_NAME}: not comparable")
    return doc
