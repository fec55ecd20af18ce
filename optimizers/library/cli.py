"""``humanoid-crawl library``: evolve a gait library into one JSON file, and show one.

    humanoid-crawl library evolve --out library.json [--budget smoke] [--optimizer ga] [--commands ...]
        (interrupted, the same command resumes it from library.checkpoint.pkl beside --out)
    humanoid-crawl library show library.json
    humanoid-crawl library follow library.json [--seed 0] [--courses 3] [--gif course.gif]
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from optimizers.common import Budget

from .checkpoint import LibraryCheckpoint, checkpoint_path
from .evolution import DEFAULT_COMMANDS, LibrarySettings, evolve_library
from .library_file import load_library, save_library
from .steering import DEFAULT_HORIZON_CYCLES, MAX_HORIZON_CYCLES, RULES


def add_parser(sub: Any, key_value: Callable[[str], tuple[str, Any]]) -> None:
    """The ``library`` command and its subcommands, on the CLI's subparsers ``sub``. ``key_value``:
    the CLI's own parser of a ``KEY=VALUE`` argument (a JSON value, else the string), passed in by
    :mod:`optimizers.common.cli` so that ``--option`` and ``--env-kw`` read as they do in every
    other command."""
    p = sub.add_parser("library", help="a library of gaits, one per command (forwards, turn, ...): evolve, show")
    lib = p.add_subparsers(dest="library_command", required=True, metavar="SUBCOMMAND")
    e = lib.add_parser("evolve", help="evolve one gait per command with an ask/tell optimiser into a JSON library")
    e.add_argument("--out", type=Path, required=True, help="the library file to write (JSON)")
    e.add_argument("--commands", default=",".join(DEFAULT_COMMANDS),
                   help=f"comma-separated, in evolution order (default {','.join(DEFAULT_COMMANDS)})")
    e.add_argument("--optimizer", default="ga", help="an ask/tell optimiser (default ga, integral frequencies)")
    e.add_argument("--option", action="append", type=key_value, default=[], metavar="KEY=VALUE",
                   help="optimiser option (repeatable)")
    e.add_argument("--budget", default="quick", help="simulated seconds per gait, or smoke, quick, paper (default quick)")
    e.add_argument("--seed", type=int, default=0)
    e.add_argument("--engine", choices=("pybullet", "mujoco"), default="pybullet")
    e.add_argument("--env-kw", action="append", type=key_value, default=[], metavar="KEY=VALUE",
                   help="environment keyword (repeatable)")
    e.add_argument("--evaluator", choices=("serial", "process"), default="serial")
    e.add_argument("--workers", type=int)
    e.add_argument("--provenance", type=Path, help="also write this JSON file: the commit, machine and packages, "
                                                   "the wall seconds (all sessions', each up to its last "
                                                   "generation) and each session's start")
    e.add_argument("--trust-checkpoint", action="store_true",
                   help="resume from a library checkpoint signed with another key (one you made on another machine)")
    s = lib.add_parser("show", help="a library's gaits: velocity, yaw rate and energy per cycle, and switching")
    s.add_argument("library", type=Path)
    f = lib.add_parser("follow", help="steer a library along HumanoidCrawlNavigate-v0 courses and score them")
    f.add_argument("library", type=Path)
    f.add_argument("--seed", type=int, default=0, help="the first course's reset seed (default 0)")
    f.add_argument("--courses", type=int, default=1, help="courses, of seeds seed, seed + 1, ... (default 1)")
    f.add_argument("--blend", action="store_true", help="crossfade over one cycle at each switch")
    f.add_argument("--rule", choices=RULES, default="bearing",
                   help="how a gait is chosen for the target: by its bearing and the gaits' names (default), or "
                        "lookahead, by the gaits' measured cycles over a short horizon")
    f.add_argument("--horizon-cycles", type=int, metavar="N",
                   help=f"--rule lookahead: the cycles it plans over, 1..{MAX_HORIZON_CYCLES} "
                        f"(default {DEFAULT_HORIZON_CYCLES})")
    f.add_argument("--env-kw", action="append", type=key_value, default=[], metavar="KEY=VALUE",
                   help="environment keyword over the library's world (repeatable), e.g. engine=mujoco")
    f.add_argument("--gif", type=Path, help="also write an animated GIF of the first course followed, its "
                                            "waypoints drawn (in the picture only: the scores are unchanged)")
    f.add_argument("--fps", type=int, default=15, help="frames per second of the GIF (default 15)")


def cmd_library(args: argparse.Namespace) -> int:
    if args.library_command == "show":
        print(describe(load_library(args.library)))
        return 0
    if args.library_command == "follow":
        return follow(args)
    env_kwargs = dict(args.env_kw) | ({"engine": args.engine} if args.engine != "pybullet" else {})
    settings = LibrarySettings(commands=tuple(args.commands.split(",")), optimizer=args.optimizer,
                               options=dict(args.option), budget=Budget.parse(args.budget), env_kwargs=env_kwargs,
                               seed=args.seed, evaluator=args.evaluator, workers=args.workers)
    for flag, path in (("--out", args.out), ("--provenance", args.provenance)):
        if path is not None:
            _check_writable(flag, path)
    # kept after every generation beside --out, so that the same command resumes an interrupted evolution
    checkpoint = LibraryCheckpoint.open(checkpoint_path(args.out), settings, args.trust_checkpoint)
    library = evolve_library(settings, progress=lambda line: print(line, file=sys.stderr), checkpoint=checkpoint)
    save_library(library, args.out)
    if args.provenance is not None:
        from optimizers.common.storage.provenance import provenance
        from optimizers.common.storage.results import write_json

        write_json(args.provenance, {**provenance(), "wall_seconds": round(checkpoint.wall_seconds),
                                     "sessions": checkpoint.sessions})
    checkpoint.remove()
    print(describe(library))
    print(f"wrote {args.out}" + (f" and {args.provenance}" if args.provenance is not None else ""))
    return 0


def _check_writable(flag: str, path: Path) -> None:
    """Refuse, before the evolution and not after it, a file that cannot be written; its folder is made now."""
    if path.exists() and not path.is_file():
        raise ValueError(f"{flag} {path} exists and is not a file")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ValueError(f"{flag} {path}: its folder cannot be made ({e.strerror})") from None
    if not os.access(path.parent, os.W_OK):
        raise ValueError(f"{flag} {path}: its folder {path.parent} is not writable")


def follow(args: argparse.Namespace) -> int:
    from .following import follow_course

    if not 1 <= args.courses <= 1000:
        raise ValueError(f"--courses must be in 1..1000; got {args.courses}")
    if args.horizon_cycles is not None and args.rule != "lookahead":
        raise ValueError(f"--horizon-cycles is the lookahead rule's; give it with --rule lookahead (got --rule "
                         f"{args.rule})")
    horizon = DEFAULT_HORIZON_CYCLES if args.horizon_cycles is None else args.horizon_cycles
    library = load_library(args.library)
    frames: list[Any] | None = None
    if args.gif is not None:
        if args.gif.suffix.lower() != ".gif":
            raise ValueError(f"--gif must name a .gif file; got {args.gif}")
        if not 1 <= args.fps <= 60:
            raise ValueError(f"--fps must be in 1..60 (the control rate); got {args.fps}")
        frames = []
    every = max(1, 60 // args.fps)
    results = [follow_course(library, args.seed + i, args.blend, dict(args.env_kw),
                             frames=frames if i == 0 else None, frame_every=every, rule=args.rule,
                             horizon_cycles=horizon)
               for i in range(args.courses)]
    if frames is not None:
        from optimizers.common.gaits.replay import write_video

        write_video(args.gif, frames, 60 / every)
    print(f"{'seed':>6s} {'reached':>8s} {'time s':>7s} {'N·m·s/m':>8s} {'path/line':>9s}")
    for r in results:
        time = "-" if r.time is None else f"{r.time:.1f}"
        print(f"{r.seed:6d} {r.reached:>4d} / {r.waypoints:<1d} {time:>7s} {r.energy_per_metre:8.0f} {r.path_ratio:9.2f}"
              + ("  diverged" if r.diverged else ""))
    reached, total = sum(r.reached for r in results), sum(r.waypoints for r in results)
    print(f"waypoints reached: {reached} of {total} ({100 * reached / total:.0f} %)")
    if args.gif is not None:
        print(f"wrote {args.gif} (the course of seed {args.seed}, {len(frames or [])} frames)")
    return 0


def describe(library: Any) -> str:
    """A library as a table: per gait its velocity, yaw rate and energy per cycle; then switching."""
    lines = [f"{'gait':15s} {'forward m/s':>11s} {'left m/s':>9s} {'yaw rad/s':>9s} {'N·m·s/cycle':>11s} "
             f"{'measured after':15s} {'evolved from':s}"]
    for g in library.gaits:
        forward, left = g.velocity_m_per_s
        lines.append(f"{g.command:15s} {forward:11.3f} {left:9.3f} {g.yaw_rate_rad_per_s:9.3f} "
                     f"{g.energy_per_cycle:11.0f} {g.measured_after:15s} {', '.join(g.evolved_from)}")
    if library.switching:
        lines.append("switching (the new gait's progress per cycle, first cycles after the switch / its steady):")
        for s in library.switching:
            retained = "-" if s.get("retained") is None else f"{s['retained']:.2f}"
            lines.append(f"  {s['from']:>14s} -> {s['to']:14s} {s['progress_per_cycle']:8.3f} / "
                         f"{s['steady_progress_per_cycle']:8.3f}  retained {retained}")
    spent = library.budget_sim_seconds
    if spent:
        lines.append(f"budget: {spent.get('evolution', 0):,.0f} sim s evolving, {spent.get('measurement', 0):,.0f} measuring")
    return "\n".join(lines)
