"""``humanoid-crawl courses``: a gait library or a saved controller scored on the held-out course suite.

    humanoid-crawl courses library.json [--engine both] [--courses 20] [--rule lookahead] [--out scores.json]
    humanoid-crawl courses results/ppo-nav-seed0            (a run trained on HumanoidCrawlNavigate-v0)

Writes the scores as plain JSON (:func:`~.course_scores.score_controller`'s document) and a
markdown table beside it, each atomically, and prints the table.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from humanoid_crawl_env.course_suite import COURSE_SUITE_NAME, COURSE_SUITE_SIZE

from .course_scores import ENGINES, markdown_table, score_controller, write_scores
from .steering import DEFAULT_HORIZON_CYCLES, MAX_HORIZON_CYCLES, RULES


def add_parser(sub: Any) -> None:
    """The ``courses`` command, on the CLI's subparsers ``sub``."""
    p = sub.add_parser("courses", help=f"score a gait library or a navigation run on the held-out course suite "
                                       f"({COURSE_SUITE_NAME}) in PyBullet and MuJoCo")
    p.add_argument("controller", type=Path, help="a gait library file, or a run folder / best.json made on "
                                                 "HumanoidCrawlNavigate-v0")
    p.add_argument("--engine", choices=("both",) + ENGINES, default="both", help="default both")
    p.add_argument("--courses", type=int, default=COURSE_SUITE_SIZE,
                   help=f"the suite's first N courses (default all {COURSE_SUITE_SIZE})")
    p.add_argument("--seconds", type=float, help="time limit of a course (default the env's, 60 s)")
    p.add_argument("--blend", action="store_true", help="a library: crossfade over one cycle at each switch")
    p.add_argument("--rule", choices=RULES,
                   help="a library: how the steering controller chooses a gait for the target (default bearing)")
    p.add_argument("--horizon-cycles", type=int, metavar="N",
                   help=f"a library, --rule lookahead: the cycles it plans over, 1..{MAX_HORIZON_CYCLES} "
                        f"(default {DEFAULT_HORIZON_CYCLES})")
    p.add_argument("--out", type=Path, help="the scores file (JSON; the table beside it as .md); default "
                                            "RUN/courses.json, or LIBRARY.courses.json (LIBRARY.courses-blend-"
                                            "lookahead3.json and so on where the steering is not the default)")
    p.add_argument("--allow-env-id", action="append", default=[], metavar="ID", help="as replay's")


def default_out(path: Path, blend: bool = False, rule: str | None = None, horizon_cycles: int | None = None) -> Path:
    """Where the scores of ``path`` go by default: in a run folder, or beside the file, named
    after the library's steering where it is not the default (so the scores of one library under
    two rules do not overwrite each other)."""
    if path.is_dir():
        return path / "courses.json"
    if path.name == "best.json":
        return path.parent / "courses.json"
    tags = (["blend"] if blend else []) + \
        ([f"lookahead{horizon_cycles or DEFAULT_HORIZON_CYCLES}"] if rule == "lookahead" else [])
    return path.with_name(path.stem + ".courses" + "".join(f"-{t}" for t in tags) + ".json")


def cmd_courses(args: argparse.Namespace) -> int:
    if isinstance(args.courses, bool) or not 1 <= args.courses <= COURSE_SUITE_SIZE:
        raise ValueError(f"--courses must be in 1..{COURSE_SUITE_SIZE}; got {args.courses}")
    out = args.out or default_out(args.controller, args.blend, args.rule, args.horizon_cycles)
    if out.suffix != ".json":
        raise ValueError(f"--out must be a .json file (the table goes beside it as .md); got {out}")
    engines = ENGINES if args.engine == "both" else (args.engine,)
    doc = score_controller(args.controller, engines, args.courses, args.seconds, args.blend,
                           tuple(args.allow_env_id), progress=lambda line: print(line, file=sys.stderr),
                           rule=args.rule, horizon_cycles=args.horizon_cycles)
    table = write_scores(doc, out)
    print(markdown_table(doc), end="")
    print(f"wrote {out} and {table}")
    return 0
