"""Copy the first edition's finished runs into the second edition's folders where they are
the very runs the second edition's commands plan, so that ``compare`` (and ``sweep``) reuse
them instead of making them again (experiments/paper-budget-v2/README.md).

    python experiments/paper-budget-v2/reuse_runs.py sweep SOURCE_SWEEP DEST_SWEEP
    python experiments/paper-budget-v2/reuse_runs.py compare SOURCE DEST TUNED_TOML ENTRY... --seeds 0 1 2

``compare`` reuses a run folder whose ``run.json`` is the run it plans (optimiser, preset,
options, config, problem, budget, seed), and refuses a folder that holds another run. So a
run is copied only when today's code plans, for the destination, exactly the ``run.json`` the
source holds: ``sweep``, a setting folder's runs into the folder of that name (the second
edition's first pass asks for the first edition's settings, in their order, under the same
names); ``compare``, each ENTRY's run of each seed with the options TUNED_TOML gives it (a run
whose tuned setting changed is not copied: the comparison makes it anew). A destination that
already has the run folder is left alone; a finished run's ``checkpoint.pkl`` is not copied.
Reads and copies files; runs nothing.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from optimizers.common import Budget, Problem
from optimizers.common.running.comparison import run_folder_name
from optimizers.common.running.runner import RunSpec, _identity, parse_entry, plan


def same_run(run_dir: Path, options: Mapping[str, Any]) -> bool:
    """Whether ``run_dir`` holds a finished run that today's code plans, with ``options``, as the
    very ``run.json`` it has."""
    if not (run_dir / "result.json").exists():
        return False
    doc = json.loads((run_dir / "run.json").read_text())
    entry = doc["optimizer"] + (f":{doc['preset']}" if doc.get("preset") else "")
    name, preset = parse_entry(entry)
    spec = RunSpec(name, Problem.from_dict(doc["problem"]), Budget(doc["budget_sim_seconds"]), doc["seed"], preset,
                   dict(options))
    try:
        return _identity(plan(spec).doc) == _identity(doc)
    except ValueError:
        return False


def copy_run(source: Path, dest: Path) -> None:
    dest.parent.mkdir(parents=True, exist_ok=True)
    shutil.copytree(source, dest, ignore=shutil.ignore_patterns("checkpoint.pkl", "checkpoint.npz", "*.tmp"))
    print(f"reuse_runs: {source} -> {dest}")


def reuse_sweep(source: Path, dest: Path) -> int:
    """Copy every finished, still-planned run of every setting folder of ``source`` into ``dest``."""
    copied = 0
    for row in json.loads((source / "sweep.json").read_text())["settings"]:
        for run_dir in sorted((source / row["folder"]).glob("*-seed*")):
            target = dest / row["folder"] / run_dir.name
            if target.exists() or not same_run(run_dir, json.loads((run_dir / "run.json").read_text())["options"]):
                continue
            copy_run(run_dir, target)
            copied += 1
    return copied


def reuse_compare(source: Path, dest: Path, tuned: Path, entries: Sequence[str], seeds: Sequence[int]) -> int:
    """Copy each entry's run of each seed from ``source`` when its options there are ``tuned``'s."""
    options = tomllib.loads(tuned.read_text()).get("options", {})
    copied = 0
    for entry in entries:
        name, preset = parse_entry(entry)
        for seed in seeds:
            folder = run_folder_name(RunSpec(name, Problem(), Budget(1.0), seed, preset, {}))
            if (dest / folder).exists() or not (source / folder).is_dir():
                continue
            if same_run(source / folder, options.get(entry, {})):
                copy_run(source / folder, dest / folder)
                copied += 1
            else:
                print(f"reuse_runs: {source / folder} is not the run {tuned} asks for; it runs anew")
    return copied


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="what", required=True)
    p = sub.add_parser("sweep")
    p.add_argument("source", type=Path)
    p.add_argument("dest", type=Path)
    p = sub.add_parser("compare")
    p.add_argument("source", type=Path)
    p.add_argument("dest", type=Path)
    p.add_argument("tuned", type=Path)
    p.add_argument("entries", nargs="+")
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    args = parser.parse_args(argv)
    if args.what == "sweep":
        copied = reuse_sweep(args.source, args.dest)
    else:
        copied = reuse_compare(args.source, args.dest, args.tuned, args.entries, args.seeds)
    print(f"reuse_runs: {copied} run(s) copied")
    return 0


if __name__ == "__main__":
    sys.exit(main())
