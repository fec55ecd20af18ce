"""Which gaits survive a change of physics engine: every run's best replayed in the other one.

``humanoid-crawl transfer DIR --engine mujoco`` takes each finished run of a comparison
folder (or one run folder), plays its ``best.json`` (open loop or closed loop alike) on the
same problem with the env's ``engine`` switched, for the final evaluation's trials (one on a
deterministic problem, ten on a varied one, from the same held-out seeds), and writes
``transfer.json`` into the run folder: per engine, ``fitness``, ``distance``, ``energy``,
``episodes`` and ``kept`` = fitness in the other engine / fitness in the one it was trained
in (the final evaluation's). The comparison's table and report then show the transfer
columns; ``DIR/transfer.md`` lists every run. A run that cannot be replayed there (a varied
world the other engine does not have yet) is reported and the others go on.
"""

from __future__ import annotations

import dataclasses
import math
import statistics
from pathlib import Path
from typing import Any

from ..contract.problem import Problem
from ..graphs.controller_files import load_controller
from ..reporting.report import cell_text
from ..storage.results import write_json, write_text
from ..storage.run_files import exists, read_final, read_result, read_transfer
from ..trials.evaluation import make_evaluator
from ..trials.robustness import diverged_of, run_suite, suite_trials
from .comparison import FINAL_EPISODES_STOCHASTIC, recorded_final_seed_base, run_folders, summarize

TRANSFER_FILE = "transfer.json"
ENGINES = ("pybullet", "mujoco")


def transfer_run(run_dir: Path, engine: str, evaluator: str = "serial", workers: int | None = None,
                 allow_env_ids: tuple[str, ...] = (), suite_episodes: int | None = None) -> dict[str, Any]:
    """The transfer of one finished run's best to ``engine``; also written to its ``transfer.json``.
    With ``suite_episodes``, the robustness suite too, run there (``suite``, ``robust_fitness``
    and ``robust_kept`` = robust fitness there / in the final evaluation)."""
    controller, made_for = load_controller(run_dir / "best.json", allow_env_ids)
    if made_for.engines:
        raise ValueError(f"{run_dir.name} was trained in every engine of {', '.join(made_for.engines)}: its "
                         f"final.json holds each engine's measures ('engines') and the transfer both ways ('transfer')")
    trained_in = made_for.env_kwargs.get("engine", "pybullet")
    if engine == trained_in:
        raise ValueError(f"{run_dir.name} was made in {engine!r} already; transfer it to another engine")
    twin = transfer_problem(made_for, engine)
    twin.make_env().close()  # a world the other engine does not have is refused here, by name
    final = read_final(run_dir) if exists(run_dir / "final.json") else {}
    # the final evaluation's very trials: its episodes, from its comparison's first seed
    episodes = int(final.get("episodes", FINAL_EPISODES_STOCHASTIC if made_for.stochastic else 1))
    seed_base = recorded_final_seed_base(run_dir)
    ev = make_evaluator(evaluator, twin, workers)
    try:
        results = ev.evaluate([controller] * episodes, seeds=[seed_base + j for j in range(episodes)])
        suite = None if suite_episodes is None else run_suite(controller, twin, ev, suite_episodes)
    finally:
        ev.close()
    out: dict[str, Any] = {key: statistics.fmean(getattr(r, key) for r in results)
                           for key in ("fitness", "distance", "energy")} | diverged_of(results)
    source = final.get("fitness", math.nan)
    out |= {"episodes": episodes, "trained_in": trained_in, "source_fitness": source,
            "kept": out["fitness"] / source if source and math.isfinite(source) else math.nan}
    if suite is not None:
        robust = final.get("robust_fitness", math.nan)
        out |= {"suite": suite["conditions"], "robust_fitness": suite["robust_fitness"],
                "suite_episodes": suite_episodes,
                "robust_kept": suite["robust_fitness"] / robust if robust and math.isfinite(robust) else math.nan}
    path = run_dir / TRANSFER_FILE
    doc = read_transfer(run_dir) if exists(path) else {}
    doc[engine] = out
    write_json(path, doc)
    return out


def transfer_folder(folder: str | Path, engine: str, evaluator: str = "serial", workers: int | None = None,
                    allow_env_ids: tuple[str, ...] = (), suite_episodes: int | None = None
                    ) -> tuple[dict[str, dict[str, Any]], dict[str, str]]:
    """Every finished run of ``folder`` (a comparison folder, or one run folder) transferred to
    ``engine`` (with ``suite_episodes``, its robustness suite too: :func:`transfer_run`); returns
    each run's transfer and each failed run's error, and for a comparison folder rewrites its
    table and report and writes ``transfer.md``."""
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}; got {engine!r}")
    if suite_episodes is not None:
        suite_trials(Problem(), suite_episodes)  # a bad suite size is refused before any run
    # An engine that is not installed is one line (its ImportError says how to install it) before any
    # run is tried or any file rewritten: else every run fails alike and transfer.md, which may hold
    # an earlier transfer made where the engine is, is rewritten as a table of that one error.
    Problem(env_kwargs={"engine": engine}).make_env().close()
    folder = Path(folder)
    single, run_dirs = run_folders(folder)
    done, errors = {}, {}
    for run_dir in run_dirs:
        try:
            result = read_result(run_dir) if exists(run_dir / "result.json") else {}
            if result.get("status") != "done" or not exists(run_dir / "best.json"):
                errors[run_dir.name] = "not finished (no result.json saying done, or no best.json)"
                continue
            done[run_dir.name] = transfer_run(run_dir, engine, evaluator, workers, allow_env_ids, suite_episodes)
        except Exception as e:  # one run's trouble must not stop the others
            errors[run_dir.name] = " ".join(f"{type(e).__name__}: {e}".split())
    if not single:
        lines = [f"Transfer to {engine}: each best replayed in it (fitness; kept = {engine} / trained-in engine).",
                 "", "| run | trained in | fitness there | fitness in " + engine + " | kept |", "|---|---|---|---|---|"]
        for name, t in done.items():
            lines.append(f"| {cell_text(name)} | {t['trained_in']} | {t['source_fitness']:.4g} | {t['fitness']:.4g} "
                         f"| {t['kept']:.2f} |")
        for name, error in errors.items():
            lines.append(f"| {cell_text(name)} | - | - | - | {cell_text(error)} |")
        write_text(folder / "transfer.md", "\n".join(lines) + "\n")
        try:
            summarize(folder, allow_env_ids, evaluate_missing=False)
        except ValueError as e:
            errors["summary"] = str(e)
    return done, errors


def transfer_problem(problem: Problem, engine: str) -> Problem:
    """``problem`` with its env on ``engine``."""
    return dataclasses.replace(problem, env_kwargs={**problem.env_kwargs, "engine": engine})
