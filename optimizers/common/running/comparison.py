"""Comparisons: many optimisers x seeds on one problem and budget, one final evaluation of
every best, and the summary of a comparison folder."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import pickle
import statistics
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..contract import registry
from ..contract.controllers import JsonController
from ..contract.problem import Budget, Problem, check_env_id
from ..graphs.controller_files import files_read, load_controller
from ..storage.provenance import code_sha256, cpu_class, distribution_versions, package_versions, provenance
from ..storage.records import Comparison, RunResult
from ..storage.results import write_json
from ..storage.run_files import (RunFileError, exists, printable, is_regular, read_bytes, read_comparison, read_final, read_json, read_result,
                                 read_run_spec, run_dirs as listed_run_dirs)
from ..trials.cross_engine_final import final_across_engines
from ..trials.evaluation import Evaluator, RayEvaluator, SerialEvaluator, default_workers, make_evaluator
from ..trials.robustness import (DEFAULT_SUITE_EPISODES, FINAL_SEED_BASE, SUITE, SUITE_SEED_BASE, diverged_of, run_suite,
                                 suite_trials)
from ..trials.scenarios import TRAINING_SEED_LIMIT
from .concurrent import Lost, check_concurrent_runs, run_in_children
from .runner import (Plan, RunFailed, RunRefused, RunSpec, budget_too_small, check_run_dir, jsonable, mark_failed,
                     parse_entry, plan, run_planned, share_trainer_cores, smallest_budget)

FINAL_EPISODES_STOCHASTIC = 10
"""Trials of the problem itself in a final evaluation when its trials differ by seed (on the
paper's deterministic problem one trial is the whole story)."""


def final_evaluation(run_dir: Path, problem: Problem, episodes: int | None = None,
                     evaluator: Evaluator | None = None, allow_env_ids: tuple[str, ...] = (),
                     suite_episodes: int = DEFAULT_SUITE_EPISODES, seed_base: int = FINAL_SEED_BASE) -> dict[str, Any]:
    """The one protocol every optimiser's best is judged by, charged to no budget.

    ``best.json`` (the file a user replays, so the evaluation judges exactly that) is run for
    ``episodes`` trials of ``problem`` (default: 1 on a deterministic problem, else
    ``FINAL_EPISODES_STOCHASTIC``; held-out seeds from ``seed_base``), averaged: ``fitness``, ``distance``,
    ``energy``, ``efficiency``. Then the robustness suite (:mod:`.robustness`): ``suite``
    (each condition's mean fitness and distance), ``robust_fitness`` and ``retention``. On a
    cross-engine problem, both in every engine, and the transfer retention both ways
    (:func:`~.cross_engine.final_across_engines`: ``episodes`` worlds, each in every engine).

    The trials run on ``evaluator`` when it is given (the comparison's open pool, in
    parallel), a trainer's policy too (PPO's: the same numbers bit for bit as in one process);
    a controller that cannot be sent to another process (:func:`_travels`)
    runs in this process.
    """
    episodes = _episodes_of(problem, episodes)
    protocol = final_protocol(run_dir, problem, episodes, suite_episodes, seed_base,  # before the files are read
                              on_ray=isinstance(evaluator, RayEvaluator))
    controller, made_for = load_controller(run_dir / "best.json", allow_env_ids)
    if jsonable(made_for.to_dict()) != jsonable(problem.to_dict()):
        raise ValueError(f"{run_dir}/best.json was made for another problem: {made_for} != {problem}")
    use = evaluator if evaluator is not None and _travels(controller) else None
    if use is None:
        protocol["machine"]["evaluator"] = "local"  # the controller stays in this process
    own = SerialEvaluator(problem) if use is None else None
    ev = use or own
    assert ev is not None
    try:
        if problem.engines:  # every engine's trials and suite, and the transfer both ways
            out = final_across_engines(controller, problem, ev, episodes, seed_base, suite_episodes)
            return out | {"episodes": episodes, "suite_episodes": suite_episodes, "protocol": protocol}
        results = ev.evaluate([controller] * episodes, seeds=[seed_base + j for j in range(episodes)])
        out: dict[str, Any] = {key: statistics.fmean(getattr(r, key) for r in results)
                               for key in ("fitness", "distance", "energy", "efficiency")}
        out |= diverged_of(results)
        suite = run_suite(controller, problem, ev, suite_episodes)
    finally:
        if own is not None:
            own.close()
    return out | {"episodes": episodes, "suite": suite["conditions"], "robust_fitness": suite["robust_fitness"],
                  "retention": suite["retention"], "suite_episodes": suite_episodes,
                  "protocol": protocol}


def final_protocol(run_dir: Path, problem: Problem, episodes: int, suite_episodes: int, seed_base: int,
                   on_ray: bool = False) -> dict[str, Any]:
    """What a final evaluation of ``run_dir``'s best depends on, recorded in its ``final.json``
    (``protocol``): the problem; the trials (``episodes`` from ``seed_base``, the robustness
    suite's conditions and ``suite_episodes``); the SHA-256 of ``best.json`` and of every file
    beside it that its controller is loaded from (the keys its kind registered, e.g. PPO's
    policy and statistics, not SB3's pickles; else every file it names); the code (this tool's files by
    :func:`~.provenance.code_sha256`, the versions of the packages that decide a result, and
    of a plugin optimiser's distribution); and the kind of machine (its
    :func:`~.provenance.cpu_class` and OpenBLAS kernel choice, since PPO's and CMA-ES's numbers
    differ between kinds; or a Ray cluster, whose machines are not known here).

    :func:`compare` reuses a ``final.json`` whose protocol is the one it would evaluate by,
    instead of running it again on every resume, so a comparison's final evaluations still
    all come from one code and one kind of machine, the one its ``comparison.json`` names."""
    files = {"best.json": _sha256(run_dir / "best.json")}
    try:
        doc = read_json(run_dir / "best.json")
    except (OSError, ValueError):
        doc = {}
    read = files_read(run_dir / "best.json", doc) if isinstance(doc, dict) else None
    try:
        named = _strings(doc) if read is None else [doc[k] for k in read if isinstance(doc.get(k), str)]
    except RecursionError:  # a crafted best.json nested too deep: its load refuses it by name
        named = []
    for value in named:  # the files the controller is loaded from (a kind may say which: not SB3's pickles)
        if value == Path(value).name and value not in files and is_regular(run_dir / value):
            files[value] = _sha256(run_dir / value)
    record = doc.get("optimizer") if isinstance(doc, dict) else None
    entry_point = record.get("entry_point") if isinstance(record, dict) else None
    plugin = distribution_versions(entry_point.partition(":")[0]) \
        if isinstance(entry_point, str) and not entry_point.startswith("optimizers.") else {}
    return jsonable({"problem": problem.to_dict(), "episodes": episodes, "seed_base": seed_base,
                      "suite_episodes": suite_episodes,
                      "suite": [{"name": c.name, "env_kwargs": dict(c.env_kwargs), "draws": c.draws} for c in SUITE],
                      "files": dict(sorted(files.items())),
                      "code": {"sha256": code_sha256(), "packages": package_versions(), "plugin": plugin},
                      "machine": {"evaluator": "ray" if on_ray else "local", "cpu_class": cpu_class(),
                                  "openblas_coretype": os.environ.get("OPENBLAS_CORETYPE")}})


def _strings(x: Any) -> list[str]:
    """Every string value in a JSON document, nested ones included."""
    if isinstance(x, str):
        return [x]
    if isinstance(x, dict):
        return [s for v in x.values() for s in _strings(v)]
    if isinstance(x, list):
        return [s for v in x for s in _strings(v)]
    return []


def _sha256(path: Path) -> str | None:
    try:
        return hashlib.sha256(read_bytes(path)).hexdigest()
    except (OSError, ValueError):
        return None


def _reusable_final(run_dir: Path, protocol: dict[str, Any]) -> dict[str, Any] | None:
    """``run_dir``'s ``final.json`` if it was evaluated by ``protocol`` exactly, else None."""
    try:
        final = read_final(run_dir)
    except (OSError, ValueError):
        return None
    return final if final.get("protocol") == protocol else None


def _episodes_of(problem: Problem, episodes: int | None) -> int:
    """A final evaluation's trials of the problem: ``episodes``, checked, or the default."""
    if episodes is None:
        episodes = FINAL_EPISODES_STOCHASTIC if problem.stochastic else 1
    _check_final_episodes(episodes)
    return episodes


def _travels(controller: Any) -> bool:
    """Whether ``controller`` can be sent to pool workers: a JSON controller always; another
    (a trainer's policy object) if it pickles. That pickle is between this tool's own processes,
    in memory: nothing is unpickled from a file."""
    if isinstance(controller, JsonController):
        return True
    try:
        pickle.dumps(controller)
    except Exception:
        return False
    return True


MAX_FINAL_EPISODES = 100
"""The most trials of the problem a final evaluation may take (its seeds then stay below the suite's)."""


def _check_final_episodes(episodes: Any) -> None:
    if isinstance(episodes, bool) or not isinstance(episodes, int) or not 1 <= episodes <= MAX_FINAL_EPISODES:
        raise ValueError(f"final_episodes must be an integer in 1..{MAX_FINAL_EPISODES}; got {episodes!r}")


def compare(entries: Sequence[str], problem: Problem, budget: Budget, seeds: Sequence[int],
            out_dir: str | Path, *, options: Mapping[str, Mapping[str, Any]] | None = None,
            evaluator: str = "process", workers: int | None = None, ray_address: str | None = None,
            final_episodes: int | None = None, progress: bool = False, trust_checkpoint: bool = False,
            suite_episodes: int | None = None, final_seed_base: int = FINAL_SEED_BASE,
            concurrent_runs: int = 1) -> Comparison:
    """Every entry (``"ga"``, ``"ga:annealed"``, ``"cma"``, ...) x every seed on one problem and
    budget, each into ``out_dir/<entry>-seed<seed>``; then the final evaluation of every best, a
    summary table (Markdown + CSV) and a curve plot. Finished runs are reused on a rerun, and so
    is a final evaluation made by the same protocol of the same files (:func:`final_protocol`).

    ``suite_episodes``: episodes per robustness condition that draws from its seed (default 10;
    1 on the ``smoke`` budget, which checks that everything runs). ``final_seed_base``: the
    first seed of the final evaluation's trials of the problem (a tuning sweep's are its own).

    Every run is checked before any starts (the optimiser, preset and options, its folder, and
    that one generation fits the budget); a bad one is refused with one line naming it. A run
    that fails once started is marked failed (``failed.txt``) and the others go on.

    ``concurrent_runs``: 1 (the default) runs one run after another in this process, on one
    evaluator shared by the runs and their final evaluations. N > 1 runs N at a time, each in a
    child process of its own (:mod:`.concurrent`; for runs that use one core each, such as SAC's
    and PPO's), with an evaluator of its own of ``workers`` workers (default ``max(1, cores //
    N)``), its run and final evaluation as above, per-run progress bars off; the results, the
    files and the report are the same as one at a time, bit for bit. Such runs need the
    optimiser found by name in a new process (a built-in or an entry point, not one registered
    in code) and the ``process`` or ``serial`` evaluator; a script that calls this, as one that
    uses the ``process`` evaluator, does so under ``if __name__ == "__main__":`` (a child
    process imports the script's module)."""
    check_concurrent_runs(concurrent_runs)
    if concurrent_runs > 1 and evaluator == "ray":
        raise ValueError("concurrent_runs > 1 gives each run an evaluator of its own: use evaluator 'process' or "
                         "'serial' (a Ray cluster already spreads one run's trials over its machines); got 'ray'")
    if final_episodes is not None:
        _check_final_episodes(final_episodes)
    _check_final_seed_base(final_seed_base, "final_seed_base")
    if suite_episodes is None:  # the smoke budget checks that everything runs: one episode a condition
        suite_episodes = 1 if budget.smoke else DEFAULT_SUITE_EPISODES
    suite_trials(problem, suite_episodes)  # a bad suite size is refused before any run
    out_dir = Path(out_dir)
    plans: list[Plan] = []
    for entry in entries:
        name, preset = parse_entry(entry)
        for s in seeds:
            plans.append(plan(RunSpec(name, problem, budget, s, preset, dict((options or {}).get(entry, {})))))
    problem.check()
    for p in plans:  # a folder holding another run is refused before anything is overwritten
        check_run_dir(out_dir / run_folder_name(p.spec), p.doc)
    for p in plans:  # a plugin's first generation may depend on its seed: each is asked
        needed = smallest_budget(p)
        if needed is not None and needed > budget.sim_seconds + 1e-9:
            too_small = budget_too_small(p.spec, needed, "its first generation")
            raise ValueError(f"run {run_folder_name(p.spec)}: {too_small}")
    if concurrent_runs > 1:
        for p in plans:  # a child process finds its optimiser by name, as a new command would
            if not registry.found_by_name(p.spec.optimizer):
                raise ValueError(f"run {run_folder_name(p.spec)}: optimizer {p.spec.optimizer!r} is registered in "
                                 f"code, in this process only; concurrent runs need an installed or importable "
                                 f"plugin (a built-in or an entry point), or concurrent_runs 1")
    protocol = {"final_episodes": final_episodes, "suite_episodes": suite_episodes, "final_seed_base": final_seed_base}
    if concurrent_runs > 1:
        runs, final = _run_concurrently(plans, out_dir, problem, protocol, concurrent_runs,
                                        {"evaluator": evaluator, "workers": workers, "ray_address": ray_address,
                                         "trust": trust_checkpoint}, progress)
    else:
        runs, final = _run_one_at_a_time(plans, out_dir, problem, protocol, evaluator, workers, ray_address,
                                         progress, trust_checkpoint)
    comparison = Comparison(runs, final, out_dir)
    write_json(out_dir / "comparison.json", {
        "entries": list(entries), "seeds": list(seeds),
        "budget": {"sim_seconds": budget.sim_seconds, "preset": budget.preset},
        "problem": problem.to_dict(), "options": jsonable(dict(options or {})),
        "evaluator": evaluator, "workers": workers, "ray_address": ray_address, "concurrent_runs": concurrent_runs,
        "final_episodes": final_episodes, "suite_episodes": suite_episodes, "final_seed_base": final_seed_base,
        "provenance": provenance()})
    _report(comparison, f"{problem.fitness} over simulated time, {len(seeds)} seed(s)", (problem.env_id,))
    return comparison


def _run_one_at_a_time(plans: list[Plan], out_dir: Path, problem: Problem, protocol: dict[str, Any], evaluator: str,
                       workers: int | None, ray_address: str | None, progress: bool, trust_checkpoint: bool
                       ) -> tuple[list[RunResult], dict[str, dict[str, Any]]]:
    """The plans one after another in this process, on one shared evaluator; their results and
    the final evaluation of each finished run (by run folder name)."""
    from tqdm.auto import tqdm

    # one evaluator for the ask/tell runs and every final evaluation (a trainer's too), opened
    # before the first run: an evaluator that cannot start stops the comparison before any run
    shared: Evaluator | None = None
    runs, final = [], {}
    try:
        for p in tqdm(plans, desc="runs", disable=not progress, dynamic_ncols=True):
            run_dir = out_dir / run_folder_name(p.spec)
            if shared is None:
                shared = make_evaluator(evaluator, problem, workers, ray_address)
            result, evaluated = _run_and_evaluate(p, run_dir, problem, protocol, shared, evaluator, workers,
                                                  ray_address, progress, trust_checkpoint)
            if evaluated is not None:
                final[run_dir.name] = evaluated
            if result.status != "done":
                final.pop(run_dir.name, None)
                if shared is not None:  # a broken worker must not fail the runs after this one
                    shared.close()
                    shared = None
            runs.append(result)
    finally:
        if shared is not None:
            shared.close()
    return runs, final


def _run_and_evaluate(p: Plan, run_dir: Path, problem: Problem, protocol: dict[str, Any], ev: Evaluator,
                      evaluator: str, workers: int | None, ray_address: str | None, progress: bool,
                      trust_checkpoint: bool) -> tuple[RunResult, dict[str, Any] | None]:
    """One run of a comparison on ``ev`` (``evaluator`` is its kind), then the final evaluation
    of its best (a ``final.json`` made by the same protocol is reused): its result, and its
    final evaluation if it finished (else None). A run that fails or is refused is recorded so
    and returned; only an interrupt goes up."""
    final_episodes, suite_episodes, final_seed_base = (protocol["final_episodes"], protocol["suite_episodes"],
                                                       protocol["final_seed_base"])
    final = None
    try:
        result = run_planned(p, run_dir, ev, workers, ray_address, progress, trust_checkpoint)
        if (run_dir / "best.json").exists():
            episodes = _episodes_of(problem, final_episodes)
            reused = None if evaluator == "ray" else _reusable_final(  # a cluster's machines: not known here
                run_dir, final_protocol(run_dir, problem, episodes, suite_episodes, final_seed_base))
            if reused is not None:  # a resumed comparison: this run's best was evaluated so already
                final = reused
            else:
                final = final_evaluation(  # its own problem's env id: the caller's
                    run_dir, problem, episodes, evaluator=ev, allow_env_ids=(problem.env_id,),
                    suite_episodes=suite_episodes, seed_base=final_seed_base)
                write_json(run_dir / "final.json", final)
    except RunFailed as e:
        result = e.result
    except RunRefused as e:  # a folder in use, a checkpoint refused: its files are left as they are
        result = RunResult(p.spec.label, p.spec.seed, run_dir, "failed", error=str(e))
        print(printable(f"run {run_dir.name} refused: {e}"), file=sys.stderr)
    except Exception as e:  # the harness's own side of the run (e.g. its final evaluation)
        result = mark_failed(p.spec, run_dir, e)
    return result, (final if result.status == "done" else None)


def _run_concurrently(plans: list[Plan], out_dir: Path, problem: Problem, protocol: dict[str, Any],
                      concurrent_runs: int, where: dict[str, Any], progress: bool
                      ) -> tuple[list[RunResult], dict[str, dict[str, Any]]]:
    """The plans ``concurrent_runs`` at a time, each in a child process (:func:`_child_run`),
    their results gathered in the plans' order. ``where``: the children's ``evaluator``,
    ``workers`` (None: ``max(1, cores // concurrent_runs)``), ``ray_address`` and ``trust``; a
    trainer's environments are laid out on ``max(1, cores // concurrent_runs)`` cores
    (:func:`~.runner.share_trainer_cores`). A plan named twice (one folder) runs once. A child
    that dies is its run's failure."""
    from tqdm.auto import tqdm

    share = max(1, default_workers() // concurrent_runs)  # of the cores, a child's
    workers = where["workers"] if where["workers"] is not None else share
    first: dict[str, Plan] = {}
    for p in plans:
        first.setdefault(run_folder_name(p.spec), p)
    folders = list(first)
    jobs = [{"spec": first[name].spec, "doc": first[name].doc, "run_dir": str(out_dir / name),
             "problem": problem, "protocol": protocol, **where, "workers": workers,
             "trainer_cores": share} for name in folders]
    with tqdm(total=len(jobs), desc="runs", disable=not progress, dynamic_ncols=True) as bar:
        values = run_in_children(_child_run, jobs, concurrent_runs, on_finished=lambda i: bar.update(1))
    outcome: dict[str, tuple[RunResult, dict[str, Any] | None]] = {}
    for name, value in zip(folders, values):
        run_dir, spec = out_dir / name, first[name].spec
        if isinstance(value, Lost):
            if not exists(run_dir / "run.json"):  # it died before claiming its folder: claimed for it, as checked
                write_json(run_dir / "run.json", first[name].doc)
            outcome[name] = (mark_failed(spec, run_dir, RuntimeError(value.reason)), None)
        else:
            result = dataclasses.replace(RunResult.from_dict(value["result"]), run_dir=run_dir)
            outcome[name] = (result, value["final"])
    runs = [outcome[run_folder_name(p.spec)][0] for p in plans]
    final = {name: f for name, (_, f) in outcome.items() if f is not None}
    return runs, final


def _child_run(job: dict[str, Any]) -> dict[str, Any]:
    """In a child process: plan the run again from its spec, plain data whose optimiser is found
    by name (the same ``run.json`` as the parent's, or it is refused), open its own evaluator,
    :func:`_run_and_evaluate`, and return its result (as ``result.json`` holds it) and final
    evaluation (or None). A trainer's environments are laid out on the child's share of the
    cores, ``job["trainer_cores"]``."""
    spec, problem, run_dir = job["spec"], job["problem"], Path(job["run_dir"])
    share_trainer_cores(job["trainer_cores"])
    p = plan(spec)
    if jsonable(p.doc) != jsonable(job["doc"]):
        raise RunRefused(f"run {run_dir.name}: its process planned another run than the comparison's (an optimiser "
                         f"that differs between processes); run it with concurrent_runs 1")
    ev = None
    try:
        try:
            ev = make_evaluator(job["evaluator"], problem, job["workers"], job["ray_address"])
        except Exception as e:  # as a run that fails: the others go on
            return {"result": mark_failed(spec, run_dir, e).to_dict(), "final": None}
        result, final = _run_and_evaluate(p, run_dir, problem, job["protocol"], ev, job["evaluator"], job["workers"],
                                          job["ray_address"], False, job["trust"])
    finally:
        if ev is not None:
            ev.close()
    return {"result": result.to_dict(), "final": final}


def summarize(out_dir: str | Path, allow_env_ids: tuple[str, ...] = (),
              evaluate_missing: bool = True) -> tuple[Comparison, list[str]]:
    """The table and the plot of a comparison folder's finished runs, running no run (a look
    at a comparison still under way, or at one whose runs came from several machines): a
    finished run without a ``final.json`` gets its final evaluation here, unless
    ``evaluate_missing`` is False (then it has no row values). Returns the comparison (its
    ``summary``: the table as text, for printing) and the names of the unfinished run folders,
    which are left out."""
    comparison, unfinished = load_finished(out_dir, allow_env_ids, evaluate_missing)
    fitness = _problem_of(comparison.runs[0].run_dir, allow_env_ids).fitness \
        if comparison.runs else "fitness"  # load_finished checked that every run has the same problem
    _report(comparison, f"{fitness} over simulated time, finished runs", allow_env_ids)
    return comparison, unfinished


def _problem_of(run_dir: Path, allow_env_ids: tuple[str, ...]) -> Problem:
    """The problem ``run_dir``'s ``run.json`` records, its env id checked; refused by file and field."""
    path = run_dir / "run.json"
    doc = read_run_spec(run_dir)["problem"]
    check_env_id(doc.get("env_id", Problem.env_id), str(path), allow_env_ids)
    try:
        return Problem.from_dict(doc)
    except (KeyError, TypeError, ValueError, AttributeError) as e:
        raise RunFileError(f"{path}: field 'problem' is not a problem ({type(e).__name__}: "
                           f"{' '.join(str(e).split())})") from None


def load_finished(out_dir: str | Path, allow_env_ids: tuple[str, ...] = (),
                  evaluate_missing: bool = True) -> tuple[Comparison, list[str]]:
    """A comparison folder's finished runs with their final evaluations, as :func:`summarize`
    reads them, writing no report (only a missing ``final.json``, as it says). Returns the
    comparison and the names of the unfinished run folders. Every file is read by
    :mod:`.run_files`' rules: a malformed one is refused in one line naming it and its field."""
    out_dir = Path(out_dir)
    dirs = listed_run_dirs(out_dir)
    if not dirs:
        raise ValueError(f"{out_dir} holds no run folders (folders with a run.json)")
    runs, final, unfinished, problems = [], {}, [], []
    for run_dir in dirs:
        problem = _problem_of(run_dir, allow_env_ids)
        if not exists(run_dir / "result.json"):
            unfinished.append(run_dir.name)
            continue
        doc = read_result(run_dir)
        try:
            result = dataclasses.replace(RunResult.from_dict(doc), run_dir=run_dir)
        except TypeError as e:  # a field this version does not know
            raise RunFileError(f"{run_dir / 'result.json'}: {' '.join(str(e).split())}") from None
        if result.status == "done" and exists(run_dir / "best.json"):
            if exists(run_dir / "final.json"):
                final[run_dir.name] = read_final(run_dir)
            elif evaluate_missing:  # by the protocol its comparison recorded
                final[run_dir.name] = final_evaluation(run_dir, problem, allow_env_ids=allow_env_ids,
                                                       **_recorded_protocol(run_dir))
                write_json(run_dir / "final.json", final[run_dir.name])
        problems.append(problem)
        runs.append(result)
    if any(p != problems[0] for p in problems):
        raise ValueError(f"{out_dir} holds runs of different problems; a table compares runs of one")
    return Comparison(_in_compare_order(runs, out_dir), final, out_dir), unfinished


def run_folders(folder: Path) -> tuple[bool, list[Path]]:
    """Whether ``folder`` is one run folder, and the run folders it is or holds (those with a
    run.json; a link to a folder there is refused). A run folder that also holds run folders
    (a run written into a comparison folder) is refused: which one was meant is not known."""
    folder = Path(folder)
    single = exists(folder / "run.json")
    inside = listed_run_dirs(folder)
    if single and inside:
        raise ValueError(f"{folder} is a run folder and also holds run folders ({inside[0].name}, ...): a run was "
                         f"written into a comparison folder; move it out, then name one of them")
    run_dirs = [folder] if single else inside
    if not run_dirs:
        raise ValueError(f"{folder} is neither a run folder nor holds any (folders with a run.json)")
    return single, run_dirs


def recorded_final_seed_base(run_dir: Path) -> int:
    """The final evaluation's first seed for a run: what its comparison recorded (a sweep's
    setting records its own), else the held-out default."""
    made = read_comparison(run_dir.parent)
    value = None if made is None else made.get("final_seed_base")
    if value is None:
        return FINAL_SEED_BASE
    _check_final_seed_base(value, f"{run_dir.parent / 'comparison.json'}: final_seed_base")
    return value


def _check_final_seed_base(value: Any, what: str) -> None:
    """The final evaluation's seeds are held out: at or above every training seed, below the suite's."""
    if isinstance(value, bool) or not isinstance(value, int) \
            or not TRAINING_SEED_LIMIT <= value <= SUITE_SEED_BASE - MAX_FINAL_EPISODES:
        raise ValueError(f"{what} must be an integer in {TRAINING_SEED_LIMIT:,}..{SUITE_SEED_BASE - MAX_FINAL_EPISODES:,} "
                         f"(held out from every training seed, apart from the suite's); got {value!r}")


def _recorded_protocol(run_dir: Path) -> dict[str, Any]:
    """The final evaluation's ``episodes``, ``suite_episodes`` and ``seed_base`` its comparison
    recorded (``comparison.json``), each where recorded, else the defaults."""
    made = read_comparison(run_dir.parent) or {}
    protocol: dict[str, Any] = {"seed_base": recorded_final_seed_base(run_dir)}
    for key, name in (("final_episodes", "episodes"), ("suite_episodes", "suite_episodes")):
        value = made.get(key)
        if isinstance(value, int) and not isinstance(value, bool) and 1 <= value <= 100:
            protocol[name] = value
    return protocol


def _in_compare_order(runs: list[RunResult], out_dir: Path) -> list[RunResult]:
    """Runs in the order of the last ``compare``'s entries and seeds (its ``comparison.json``),
    so that its table and a later summary's list the optimisers alike; else by folder name."""
    made = read_comparison(out_dir)
    if not made or "entries" not in made or "seeds" not in made:
        return runs
    entries, seeds = list(made["entries"]), list(made["seeds"])

    def place(r: RunResult) -> tuple[int, int, str]:
        return (entries.index(r.label) if r.label in entries else len(entries),
                seeds.index(r.seed) if r.seed in seeds else len(seeds), r.run_dir.name)

    return sorted(runs, key=place)


def evaluate_runs(folder: str | Path, *, evaluator: str = "process", workers: int | None = None,
                  ray_address: str | None = None, final_episodes: int | None = None,
                  suite_episodes: int = DEFAULT_SUITE_EPISODES, allow_env_ids: tuple[str, ...] = ()
                  ) -> tuple[list[Path], dict[str, str], str]:
    """The final evaluation, robustness suite included, of finished runs, run again: ``folder``
    is one run folder or a comparison folder (then its summary is rewritten too). Each run's
    ``final.json`` is replaced; a run whose evaluation fails is reported and the others go on.
    Returns the run folders evaluated, the error of each that failed, and the summary table
    this call computed ("" for one run folder, or where no summary could be made)."""
    folder = Path(folder)
    single, run_dirs = run_folders(folder)
    suite_trials(Problem(), suite_episodes)
    if final_episodes is not None:
        _check_final_episodes(final_episodes)
    done, errors = [], {}
    evaluators: dict[str, Evaluator] = {}
    try:
        for run_dir in run_dirs:
            try:
                problem = _problem_of(run_dir, allow_env_ids)
                result = read_result(run_dir) if exists(run_dir / "result.json") else {}
                if result.get("status") != "done" or not exists(run_dir / "best.json"):
                    errors[run_dir.name] = "not finished (no result.json saying done, or no best.json)"
                    continue
                key = json.dumps(problem.to_dict(), sort_keys=True)
                if key not in evaluators:
                    evaluators[key] = make_evaluator(evaluator, problem, workers, ray_address)
                final = final_evaluation(run_dir, problem, final_episodes, evaluator=evaluators[key],
                                         allow_env_ids=allow_env_ids, suite_episodes=suite_episodes,
                                         seed_base=recorded_final_seed_base(run_dir))
                write_json(run_dir / "final.json", final)
                done.append(run_dir)
            except Exception as e:  # one run's bad files must not stop the others
                kept = " (its old final.json is left as it was)" if exists(run_dir / "final.json") else ""
                errors[run_dir.name] = " ".join(f"{type(e).__name__}: {e}".split()) + kept
    finally:
        for ev in evaluators.values():
            ev.close()
    summary = ""
    if not single and done:
        try:
            summary = summarize(folder, allow_env_ids, evaluate_missing=False)[0].summary
        except ValueError as e:  # e.g. runs of several problems: each final.json is written all the same
            errors["summary"] = str(e)
    return done, errors, summary


def _report(comparison: Comparison, title: str, allow_env_ids: tuple[str, ...] = ()) -> None:
    """summary.md/.csv/.json, curves.png, profile.png and report.html of a comparison folder."""
    from ..reporting.report import plot_curves, plot_profiles, write_summary
    from ..reporting.report_page import write_report

    rows = write_summary(comparison)  # and comparison.summary, the table as text
    plot_curves([r.run_dir for r in comparison.runs if r.status == "done"], comparison.out_dir / "curves.png",
                title=title)
    plot_profiles(comparison, comparison.out_dir / "profile.png")
    write_report(comparison, rows, title, allow_env_ids=allow_env_ids)


def run_folder_name(spec: RunSpec) -> str:
    return f"{spec.label.replace(':', '-')}-seed{spec.seed}"
