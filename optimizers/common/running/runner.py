"""The run loop: one optimiser on one seed into a run folder, for both optimiser shapes.

A run folder holds::

    run.json          everything needed to reproduce the run (optimiser, preset, options, config, problem, budget, seed)
    curve.jsonl       one line per generation: simulated and wall seconds, best-so-far, batch best and median, plugin stats
    best.json         the best controller (JSON; a trainer's manifest pointing at its policy files)
    checkpoint.pkl    the whole state after the last generation or update (the optimiser's + the harness's counters);
                      checkpoint.npz instead for a trainer whose state is plain data (Trainer.CHECKPOINT_FORMAT)
    sessions.jsonl    one line per start of the run, first or resumed: the simulated seconds it went on
                      from, the time, the code's commit, the machine (a run resumed elsewhere says so)
    result.json       written last: status, best result, budget used, wall time
    failed.txt        only if the run failed: the traceback (result.json then says why in one line)

Every file is written atomically. A killed run resumes from ``checkpoint.pkl`` and ends with
exactly the result of an uninterrupted run. An ask/tell run's state is saved after each
``tell``, and a generation cut short is simply asked again, identically, from that state; a
trainer saves its own state (PPO: after every update, environments mid-episode included)
through ``ctx.save_checkpoint``.

Everything a plugin does is checked where it enters the harness: an exception it raises, or
output that breaks the contract, fails the run with one line naming the plugin and the method
(:class:`~optimizers.common.contract.plugin.PluginError`), and ``failed.txt`` holds the traceback.
"""

from __future__ import annotations

import fcntl
import functools
import inspect
import json
import math
import os
import pickle
import stat
import statistics
import sys
import time
import traceback
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import hashlib

from ..contract import moved, registry
from ..contract.controllers import Controller, controller_kind
from ..contract.plugin import (CHECKPOINT_FILES, CHECKPOINT_FORMATS, AskTellOptimizer, BudgetSpent, OptimizerConfig,
                               PluginError, Trainer, TrainingContext, check_statistics, config_from_dict,
                               contract_warning, recorded_config)
from ..contract.problem import Budget, EpisodeResult, Problem
from ..graphs.controller_files import SCHEMA_VERSION, body_of, controller_document, optimizer_record
from ..storage import plain_state
from ..storage.journal import EpisodeJournal
from ..storage.provenance import session_record
from ..storage.records import SESSIONS_FILE, RunResult, read_sessions
from ..storage.results import write_bytes, write_json, write_jsonl
from ..storage.run_files import (RunFileError, exists, printable, read_bytes, read_json, read_jsonl, read_result,
                                 run_dirs as listed_run_dirs)
from ..storage.signing import PICKLE_RISK, PLAIN_RISK, UntrustedFile, check_key, sign, verify
from ..trials.evaluation import Evaluator, SerialEvaluator, default_workers, make_evaluator, process_start_method
from ..trials.scenarios import MAX_RUN_SEED, TRAINING_SEED_LIMIT, evaluate_on_scenarios, scenario_seeds

CHECKPOINT_VERSION = 4
"""2: trainer checkpoints (with the best policy files); 3: the framework in ``optimizers.common``,
the ask/tell base class keeping the generation count and the pending batch; 4: training
scenarios (each generation's reset seeds; a version-3 checkpoint of a deterministic problem,
whose trials do not depend on the seed, still resumes)."""


@dataclass(frozen=True)
class RunSpec:
    """One optimiser (with an optional preset and option overrides) on one seed, problem and budget."""

    optimizer: str
    problem: Problem
    budget: Budget
    seed: int
    preset: str | None = None
    options: Mapping[str, Any] = field(default_factory=dict)

    @property
    def label(self) -> str:
        return self.optimizer + (f":{self.preset}" if self.preset else "")

    def optimizer_class(self) -> type[AskTellOptimizer] | type[Trainer]:
        return registry.get(self.optimizer)


@dataclass(frozen=True)
class Plan:
    """A checked :class:`RunSpec`: its optimiser class, its config (built once) and its ``run.json``."""

    spec: RunSpec
    cls: type[AskTellOptimizer] | type[Trainer]
    config: OptimizerConfig
    smoke_options: dict[str, Any] | None
    """The class's ``SMOKE_OPTIONS`` if the budget is ``smoke`` (applied after the preset, before the options)."""
    doc: dict[str, Any]

    def build(self) -> AskTellOptimizer | Trainer:
        """A new optimiser, as the harness builds it; whatever its constructor raises is a PluginError."""
        spec = self.spec
        if _takes_budget(self.cls):
            optimizer = _plugin(spec.label, "the constructor", self.cls, self.config, spec.problem, spec.seed,
                                budget=spec.budget)
        else:
            contract_warning(spec.label, "a constructor without the budget keyword",
                             "take it: __init__(self, config, problem, seed, budget=None), and call "
                             "super().__init__(config, problem, seed, budget)")
            optimizer = _plugin(spec.label, "the constructor", self.cls, self.config, spec.problem, spec.seed)
            optimizer.budget = spec.budget
        if not hasattr(optimizer, "budget") or (isinstance(optimizer, AskTellOptimizer)
                                                and not hasattr(optimizer, "generation")):
            raise PluginError(f"{spec.label}: the constructor must call super().__init__(config, problem, seed, "
                              f"budget)")
        return optimizer


def _diverged_count(results: list[EpisodeResult]) -> dict[str, int]:
    """A generation's curve key ``diverged``: how many of its evaluations' physics diverged (each
    scored 0 and never the best); left out where none did, so other runs' curves keep their layout."""
    n = sum(r.terminated for r in results)
    return {"diverged": n} if n else {}


def _takes_budget(cls: type) -> bool:
    """Whether ``cls(config, problem, seed, budget=...)`` is accepted (contract 2); contract 1's
    constructors took three arguments."""
    try:
        parameters = inspect.signature(cls.__init__).parameters.values()
    except (TypeError, ValueError):
        return True
    return any(p.name == "budget" or p.kind is p.VAR_KEYWORD for p in parameters)


def plan(spec: RunSpec) -> Plan:
    """Check a run before anything is written: the optimiser exists and is valid, the preset
    and options parse, and the preset's fitness is the problem's (one clear line each)."""
    if isinstance(spec.seed, bool) or not isinstance(spec.seed, int) or not 0 <= spec.seed <= MAX_RUN_SEED:
        raise ValueError(f"seed must be an integer in 0..{MAX_RUN_SEED:,} (a trainer resets its environments with "
                         f"the seed + their index, which must stay below {TRAINING_SEED_LIMIT:,}: the seeds from there "
                         f"up are the final evaluation's and the robustness suite's, held out); got {spec.seed!r}")
    cls = spec.optimizer_class()
    presets: Mapping[str, Mapping[str, Any]] = cls.PRESETS
    if spec.preset is not None and spec.preset not in presets:
        raise ValueError(f"unknown preset {spec.preset!r} for optimizer {spec.optimizer!r}; "
                         f"available: {sorted(presets) or 'none'}")
    wanted = cls.PRESET_FITNESS.get(spec.preset) if spec.preset else None
    if wanted is not None and wanted != spec.problem.fitness:
        raise ValueError(f"{spec.label} is meant for fitness {wanted!r}, but the problem's is "
                         f"{spec.problem.fitness!r}; pass --fitness {wanted}")
    smoke = dict(cls.SMOKE_OPTIONS) if spec.budget.smoke else None
    values = {**presets.get(spec.preset, {}), **(smoke or {}), **dict(spec.options)}
    config = config_from_dict(cls.Config, values)
    doc = {"optimizer": spec.optimizer, "preset": spec.preset, "options": jsonable(dict(spec.options)),
           "config": jsonable(recorded_config(config)), "problem": jsonable(spec.problem.to_dict()),
           "budget_sim_seconds": spec.budget.sim_seconds, "seed": spec.seed}
    if smoke is not None:
        doc["smoke_options"] = jsonable(smoke)
    info = _plugin(spec.label, "run_info()", cls.run_info, config, spec.problem, spec.budget)
    if info is not None:
        if not isinstance(info, Mapping):
            raise PluginError(f"{spec.label}: run_info() must return a dict or None; got {type(info).__name__}")
        doc["run_info"] = jsonable(dict(info))
    return Plan(spec, cls, config, smoke, doc)


def parse_entry(entry: str) -> tuple[str, str | None]:
    """``"ga:annealed"`` -> ("ga", "annealed"); ``"cma"`` -> ("cma", None)."""
    name, _, preset = entry.partition(":")
    return name, preset or None


def jsonable(x: Any) -> Any:
    """``x`` as JSON reads it back (what ``run.json`` and ``comparison.json`` record): arrays and
    NumPy numbers through ``tolist()``, anything else JSON cannot hold as its ``str``."""
    return json.loads(json.dumps(x, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o)))


def _plugin(label: str, what: str, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
    """Call plugin code; anything it raises (``sys.exit`` included) becomes one PluginError line."""
    try:
        return fn(*args, **kwargs)
    except (PluginError, BudgetSpent):
        raise
    except (Exception, SystemExit) as e:
        raise PluginError(f"{label}: {what} raised {type(e).__name__}: {e}") from e


class RunRefused(ValueError):
    """A run that cannot start or resume as asked (its folder is left as it was): one line."""


class BudgetTooSmall(RunRefused):
    """The budget cannot pay for the optimiser's first generation (or first update)."""

    def __init__(self, message: str, needed: float) -> None:
        super().__init__(message)
        self.needed = needed


def _min_budget(label: str, trainer: Trainer) -> float:
    needed = _plugin(label, "min_budget_seconds()", trainer.min_budget_seconds)
    if isinstance(needed, bool) or not isinstance(needed, (int, float)) or not math.isfinite(needed) or needed < 0:
        raise PluginError(f"{label}.min_budget_seconds() must return a finite number of simulated seconds >= 0; "
                          f"got {needed!r}")
    return float(needed)


def smallest_budget(p: Plan) -> float | None:
    """Simulated seconds the run's first generation (ask/tell: the first batch's trials) or
    first update (a trainer's ``min_budget_seconds``) needs; None if the plugin fails to say
    (its run will fail by itself)."""
    try:
        optimizer = p.build()
        if isinstance(optimizer, AskTellOptimizer):
            return len(_plugin(p.spec.label, "ask()", optimizer.ask)) * p.spec.problem.evaluation_seconds
        return _min_budget(p.spec.label, optimizer)
    except PluginError:
        return None


def budget_too_small(spec: RunSpec, needed: float, what: str) -> BudgetTooSmall:
    """The error for a budget below ``needed`` simulated seconds, the least ``what`` (e.g. "its first
    update") takes: it names the smallest budget that fits."""
    return BudgetTooSmall(f"budget {spec.budget.sim_seconds:g} sim s is too small for {what} ({needed:g} sim s); "
                          f"the smallest budget that fits is {needed:g} sim s", needed)


class RunFailed(Exception):
    """A run that failed: ``result`` (status ``failed``, its one-line ``error``) is in result.json
    and the traceback in failed.txt."""

    def __init__(self, result: RunResult) -> None:
        super().__init__(result.error)
        self.result = result


class BudgetMeter:
    """Simulated seconds charged so far; the single place where a budget is spent."""

    def __init__(self, budget: Budget, used: float = 0.0, on_charge: Callable[[float], None] | None = None):
        self.budget, self.used, self._on_charge = budget, used, on_charge

    @property
    def left(self) -> float:
        return self.budget.sim_seconds - self.used

    def fits(self, sim_seconds: float) -> bool:
        return self.used + sim_seconds <= self.budget.sim_seconds + 1e-9

    def charge(self, sim_seconds: float) -> None:
        self.used += sim_seconds
        if self._on_charge is not None:
            self._on_charge(sim_seconds)


class _Best:
    """The best result so far."""

    def __init__(self) -> None:
        self.result: EpisodeResult | None = None

    def offer(self, result: EpisodeResult) -> bool:
        if result.terminated:  # the physics blew up: not a gait (the paper's §3 engine fault)
            return False
        if self.result is None or result.fitness > self.result.fitness:
            self.result = result
            return True
        return False


# -- one run ---------------------------------------------------------------------------------------

def run(optimizer: str | RunSpec, problem: Problem | None = None, budget: Budget | None = None,
        seed: int = 0, run_dir: str | Path = "results/run", *, preset: str | None = None,
        options: Mapping[str, Any] | None = None, evaluator: str | Evaluator = "process",
        workers: int | None = None, ray_address: str | None = None, progress: bool = False,
        trust_checkpoint: bool = False) -> RunResult:
    """Run one optimiser on one seed into ``run_dir``; resume it if the folder holds a checkpoint
    (signed with this user's key, and of this very run; ``trust_checkpoint`` skips the signature).

    ``optimizer`` is a registered name (``"ga"``, ``"ga:annealed"`` with a preset) or a RunSpec.
    Bad input (an unknown optimiser, preset or option, a budget too small for one generation)
    raises ``ValueError`` (or :class:`PluginError` for a broken plugin class) before anything
    is run. A run that fails once started (the plugin raised or broke its contract) is
    recorded as failed (``result.json``, ``failed.txt``) and raises :class:`RunFailed`.
    """
    if isinstance(optimizer, RunSpec):
        spec = optimizer
    else:
        name, entry_preset = parse_entry(optimizer)
        spec = RunSpec(name, problem or Problem(), budget or Budget.parse("smoke"), seed,
                       preset or entry_preset, dict(options or {}))
    p = plan(spec)
    spec.problem.check()
    return run_planned(p, Path(run_dir), evaluator, workers, ray_address, progress, trust_checkpoint,
                       allow_link=True)  # the folder the user named may be a link of theirs


def run_planned(p: Plan, run_dir: Path, evaluator: str | Evaluator, workers: int | None,
                ray_address: str | None, progress: bool, trust: bool = False, allow_link: bool = False) -> RunResult:
    """:func:`run` of a plan already made (and its problem checked), in ``run_dir``, under its
    :class:`RunLock`: what a comparison calls for each of its runs, on its shared evaluator.
    ``allow_link``: ``run_dir`` is a folder the user named, which may be a link of theirs."""
    check_run_dir(run_dir, p.doc, allow_link)  # before the lock, which is made inside the folder
    with RunLock(run_dir):
        return _run_locked(p, run_dir, evaluator, workers, ray_address, progress, trust, allow_link)


class RunLock:
    """The run folder, locked for the run's life (``run.lock``, an exclusive ``flock``): a second
    command on the same folder is refused with the process that holds it. The lock file is
    removed when the run ends (while still locked), so a finished folder holds none; a process
    that opened it just before is refused, since its lock is then on a file no longer there."""

    def __init__(self, run_dir: Path) -> None:
        self.path = Path(run_dir) / "run.lock"
        self._fd: int | None = None

    def __enter__(self) -> RunLock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:  # never through a symlink: a folder someone sent could point run.lock at any file of yours
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NOCTTY, 0o644)
        except OSError as e:
            raise RunRefused(f"{self.path} cannot be used as the run's lock ({e.strerror}); remove it") from None
        try:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                raise RunRefused(f"{self.path} is not a regular file; remove it")
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.read(fd, 64).decode(errors="replace").strip() or "another process"
                raise RunRefused(f"run folder {self.path.parent} is in use by process {holder}; wait for it to "
                                 f"end, or choose another folder") from None
            try:
                current = os.lstat(self.path)
            except FileNotFoundError:
                current = None
            if current is None or (current.st_dev, current.st_ino) != (os.fstat(fd).st_dev, os.fstat(fd).st_ino):
                raise RunRefused(f"run folder {self.path.parent} was in use by another process a moment ago; run "
                                 f"the command again")
            os.ftruncate(fd, 0)
            os.write(fd, f"{os.getpid()}\n".encode())
        except BaseException:
            os.close(fd)
            raise
        self._fd = fd
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._fd is not None:
            self.path.unlink(missing_ok=True)  # still locked: nobody else holds this file
            fcntl.flock(self._fd, fcntl.LOCK_UN)
            os.close(self._fd)
            self._fd = None


def _run_locked(p: Plan, run_dir: Path, evaluator: str | Evaluator, workers: int | None,
                ray_address: str | None, progress: bool, trust: bool, allow_link: bool = False) -> RunResult:
    spec = p.spec
    try:
        check_key()  # a broken key refuses the run before any work, not at its first checkpoint
    except (ValueError, OSError) as e:
        raise RunRefused(str(e)) from None
    created = _claim_run_dir(run_dir, p.doc, allow_link)
    finished = run_dir / "result.json"
    if exists(finished):
        try:
            done = replace(RunResult.from_dict(read_result(run_dir)), run_dir=run_dir)  # here, not
            # wherever a sent result.json says
        except (ValueError, TypeError) as e:
            raise ValueError(f"{finished} is corrupt ({' '.join(str(e).split())}); delete it to finish the run "
                             f"again") from None
        if done.status == "done":
            return done
    own_evaluator = not isinstance(evaluator, Evaluator)
    ev: Evaluator | None = None
    try:
        if issubclass(p.cls, Trainer):
            result = _run_trainer(p, run_dir, progress=progress, trust=trust)
        else:
            ev = make_evaluator(evaluator, spec.problem, workers, ray_address) if own_evaluator else evaluator
            result = _run_ask_tell(p, run_dir, evaluator=ev, progress=progress, trust=trust)
    except (KeyboardInterrupt, RunRefused):
        if created and not any((run_dir / f).exists() for f in (*CHECKPOINT_FILES.values(), "curve.jsonl")):
            (run_dir / "run.json").unlink()  # nothing was done: leave the folder free for another run
            (run_dir / SESSIONS_FILE).unlink(missing_ok=True)
        raise
    except (Exception, SystemExit) as e:
        raise RunFailed(mark_failed(spec, run_dir, e)) from e
    finally:
        if own_evaluator and ev is not None:
            ev.close()
    (run_dir / "failed.txt").unlink(missing_ok=True)  # a rerun that succeeded leaves no stale failure
    return result


def one_line(e: BaseException) -> str:
    """An exception as the one line a user reads."""
    if isinstance(e, PluginError):
        return str(e)
    return f"{type(e).__name__}: {e}" if str(e) else type(e).__name__


def mark_failed(spec: RunSpec, run_dir: Path, e: BaseException) -> RunResult:
    """Record a failed run: failed.txt (the traceback), result.json (status failed, one line); say so on stderr."""
    run_dir.mkdir(parents=True, exist_ok=True)
    write_bytes(run_dir / "failed.txt", "".join(traceback.format_exception(e)).encode())
    result = RunResult(spec.label, spec.seed, run_dir, "failed", error=one_line(e))
    write_json(run_dir / "result.json", result.to_dict())
    print(printable(f"run {run_dir.name} failed: {result.error} (traceback in {run_dir / 'failed.txt'})"),
          file=sys.stderr)
    return result


def check_run_dir(run_dir: Path, spec_doc: dict[str, Any], allow_link: bool = False) -> bool:
    """Whether ``run_dir`` already holds this very run; an error if it holds another one, is a
    comparison folder, or is a link (unless ``allow_link``: a folder the user named, not one
    found inside a comparison folder)."""
    path = run_dir / "run.json"
    if run_dir.is_symlink() and not allow_link:
        raise ValueError(f"run folder {run_dir} is a symbolic link; name a real folder, so that every file is "
                         f"written where it says")
    if exists(run_dir / "comparison.json") or listed_run_dirs(run_dir):
        raise ValueError(f"{run_dir} is a comparison folder (it holds run folders or a comparison.json); "
                         f"give the run a folder of its own, e.g. {run_dir / 'run-name'}")
    if not exists(path):
        return False
    try:
        existing = read_json(path)
    except ValueError as e:
        raise ValueError(f"{e}; remove the folder to start this run afresh") from None
    if _identity(existing) != _identity(spec_doc):
        # a failed run is most often one refused at its start (a SAC buffer too large for memory), rerun with
        # the option its line suggested: say that removing the folder is safe enough to consider
        failed = exists(run_dir / "result.json") and _failed(run_dir)
        raise ValueError(f"{run_dir} holds a different run (see its run.json); choose another folder"
                         + (", or remove this one: its run failed (see its result.json)" if failed else ""))
    return True


def _failed(run_dir: Path) -> bool:
    """Whether ``run_dir``'s result.json says its run failed (False for one that cannot be read)."""
    try:
        return read_result(run_dir)["status"] == "failed"
    except (RunFileError, ValueError):
        return False


def _claim_run_dir(run_dir: Path, spec_doc: dict[str, Any], allow_link: bool = False) -> bool:
    """Write run.json, or check that the folder already holds this very run; True if written now."""
    if check_run_dir(run_dir, spec_doc, allow_link):
        return False
    run_dir.mkdir(parents=True, exist_ok=True)
    write_json(run_dir / "run.json", spec_doc)
    return True


def _progress_bar(spec: RunSpec, enabled: bool):
    from tqdm.auto import tqdm

    return tqdm(total=spec.budget.sim_seconds, unit="sim s", desc=f"{spec.label} seed {spec.seed}",
                disable=not enabled, leave=False, dynamic_ncols=True)


class WorkersDied(RuntimeError):
    """The evaluator's workers died twice in one generation."""


def _evaluate_batch(spec: RunSpec, evaluator: Evaluator, controllers: list, generation: int) -> list[EpisodeResult]:
    """The batch's results, each the mean over the problem's K scenarios of this generation
    (:mod:`.scenarios`). A worker that dies (a killed process, a dead Ray actor) gets the
    generation run once more on fresh workers, from the same state (the batch asked after the
    last checkpoint); a second death fails the run in one line."""
    label = spec.label
    seeds = scenario_seeds(spec.seed, generation, spec.problem.worlds)
    for attempt in (1, 2):
        try:
            return evaluate_on_scenarios(evaluator, controllers, spec.problem, seeds)
        except KeyboardInterrupt:
            raise
        except Exception as e:
            if not Evaluator.worker_died(e):  # a controller that cannot be sent to a worker, or whose actions raise
                raise PluginError(f"{label}: a trial of a controller from ask() raised {type(e).__name__}: {e}") from e
            if attempt == 2:
                raise WorkersDied(f"the evaluator's workers died twice in generation {generation + 1} "
                                  f"({type(e).__name__}); rerun the same command to resume from the last "
                                  f"checkpoint") from e
            print(f"{label}: a worker died ({type(e).__name__}); running generation {generation + 1} again on "
                  f"fresh workers", file=sys.stderr)
            evaluator.restart()
    raise AssertionError("unreachable")


def _run_ask_tell(p: Plan, run_dir: Path, *, evaluator: Evaluator, progress: bool, trust: bool = False) -> RunResult:
    spec, label = p.spec, p.spec.label
    checkpoint = run_dir / CHECKPOINT_FILES["pickle"]
    state = _load_checkpoint(checkpoint, p, trust) if exists(checkpoint) else None
    if state is None:
        optimizer = p.build()
        curve: list[dict[str, Any]] = []
        best, best_doc, used, wall = _Best(), None, 0.0, 0.0
    else:
        optimizer, curve, best, best_doc = state["optimizer"], state["curve"], _Best(), state["best_doc"]
        best.result = state["best_result"]
        used, wall = state["sim_seconds_used"], state["wall_seconds"]
    assert isinstance(optimizer, AskTellOptimizer)
    trial = spec.problem.evaluation_seconds  # K trials per controller
    record = optimizer_record(spec.optimizer)
    meter = BudgetMeter(spec.budget, used)
    if optimizer.generation == 0 and not _plugin(label, "done", lambda: optimizer.done):
        first = len(_plugin(label, "ask()", optimizer.ask))
        if not meter.fits(first * trial):
            k = spec.problem.scenarios
            what = f"{first} trials of {trial:g} s" if k == 1 else f"{first} evaluations of {k} x {trial / k:g} s"
            raise budget_too_small(spec, first * trial, f"one generation of {what}")
    record_session(run_dir, used)
    bar = _progress_bar(spec, progress)
    bar.update(used)
    meter._on_charge = bar.update
    start = time.perf_counter() - wall
    try:
        # stop when the optimiser is done, or before a generation that would overspend the budget
        while not _plugin(label, "done", lambda: optimizer.done):
            controllers = _plugin(label, "ask()", optimizer.ask)
            if not meter.fits(len(controllers) * trial):
                break
            results = _evaluate_batch(spec, evaluator, controllers, optimizer.generation)
            meter.charge(sum(r.sim_seconds for r in results))
            fitness = [r.fitness for r in results]
            extra = _plugin(label, "tell()", optimizer.tell, controllers, fitness)
            top = max(range(len(results)), key=lambda i: (results[i].fitness, -i))  # first of the fittest
            if best.offer(results[top]):
                best_doc = _plugin(label, "to_dict() of its best controller", controller_document,
                                   controllers[top], spec.problem, record, {"result": results[top].to_dict()})
                write_json(run_dir / "best.json", best_doc)
            curve.append({"generation": optimizer.generation, "sim_seconds": meter.used,
                          "wall_seconds": time.perf_counter() - start,
                          "best": best.result.fitness if best.result else float("nan"),
                          "batch_best": max(fitness), "median": statistics.median(fitness), **extra,
                          **_diverged_count(results)})
            write_jsonl(run_dir / "curve.jsonl", curve)
            state = {"run": run_fingerprint(p.doc), "optimizer_class": _class_path(p.cls), "optimizer": optimizer,
                     "curve": curve, "best_result": best.result, "best_doc": best_doc,
                     "sim_seconds_used": meter.used, "wall_seconds": time.perf_counter() - start}
            _save_checkpoint(checkpoint, _plugin(label, "pickling it for the checkpoint", _pickle_state, state))
    finally:
        bar.close()
    if best_doc is not None:  # a resumed run rewrites what the checkpoint knows, in case a kill cut it
        write_json(run_dir / "best.json", best_doc)
    write_jsonl(run_dir / "curve.jsonl", curve)
    return _finish(spec, run_dir, best.result, meter.used, time.perf_counter() - start, optimizer.generation)


def record_session(run_dir: Path, from_sim_seconds: float) -> None:
    """Add this start of the run to its ``sessions.jsonl``: the simulated seconds it goes on
    from (0 for a fresh run, a checkpoint's for a resumed one), the time, the code's commit and
    the machine. A run's numbers can depend on the kind of CPU that made them (PPO's, CMA-ES's:
    docs/comparing.md), and a long run may be resumed on another machine; the file
    says which machine made which stretch of the budget."""
    path = run_dir / SESSIONS_FILE
    try:
        sessions = read_sessions(path)
    except ValueError:
        raise RunRefused(f"{path} is corrupt; delete it to go on (it only records where the run was made)") from None
    sessions.append(session_record(len(sessions) + 1, from_sim_seconds=from_sim_seconds))
    write_jsonl(path, sessions)


def _finish(spec: RunSpec, run_dir: Path, best: EpisodeResult | None, used: float, wall: float,
            generations: int) -> RunResult:
    result = RunResult(spec.label, spec.seed, run_dir, "done",
                       best.fitness if best else float("nan"), best.to_dict() if best else None,
                       used, wall, generations)
    write_json(run_dir / "result.json", result.to_dict())
    return result


def _identity(doc: Mapping[str, Any]) -> dict[str, Any]:
    """What makes a run the run it is: its ``run.json`` but for ``run_info``, which is worked
    out from the rest (and may differ in the last bit between machines)."""
    return {k: v for k, v in doc.items() if k != "run_info"}


def run_fingerprint(doc: Mapping[str, Any]) -> str:
    """SHA-256 of a run's ``run.json`` (but ``run_info``): a checkpoint belongs to exactly one run."""
    return hashlib.sha256(json.dumps(_identity(doc), sort_keys=True).encode()).hexdigest()


def _pickle_state(state: dict[str, Any]) -> bytes:
    return pickle.dumps({"version": CHECKPOINT_VERSION, **state}, protocol=pickle.HIGHEST_PROTOCOL)


PLAIN_TYPES = {"EpisodeJournal": EpisodeJournal, "EpisodeResult": EpisodeResult}
"""The dataclasses a plain checkpoint may hold: the environments' journals, the best's result."""


def _save_checkpoint(path: Path, state: dict[str, Any] | bytes, plain: bool = False) -> None:
    # pickle: a checkpoint is the optimiser's whole live state, signed with this user's key
    # (optimizers.common.storage.signing) and read back only when the signature holds. Controllers for
    # people to share are plain data (best.json), never pickles. A plain trainer's state is
    # plain data (storage.plain_state), signed the same way and read without unpickling.
    if plain:
        assert isinstance(state, dict)
        data = plain_state.encode({"version": CHECKPOINT_VERSION, **state}, PLAIN_TYPES)
    else:
        data = state if isinstance(state, bytes) else _pickle_state(state)
    write_bytes(path, sign(data))


def _load_checkpoint(path: Path, plan: Plan | None = None, trust: bool = False, plain: bool = False) -> dict[str, Any]:
    """The state in a checkpoint, once its signature holds (or ``trust``), and only if it is of
    this very run (``plan``): its run.json fingerprint and optimiser class. ``plain``: the
    checkpoint of a plain trainer, read as plain data (storage.plain_state), never unpickled."""
    try:
        data = verify(read_bytes(path), f"checkpoint {path}", trust, risk=PLAIN_RISK if plain else PICKLE_RISK)
    except (UntrustedFile, RunFileError) as e:
        raise RunRefused(str(e)) from None
    if plain:
        try:
            state = plain_state.decode(data, f"checkpoint {path}", PLAIN_TYPES)
        except plain_state.PlainStateError as e:
            raise RunRefused(f"{e}; delete it to restart the run") from None
    else:
        try:
            with moved.silenced():  # a 0.2.0 checkpoint names its classes by their former modules
                state = pickle.loads(data)
        except (ModuleNotFoundError, AttributeError):  # classes that moved: an older layout's checkpoint
            raise RunRefused(f"checkpoint {path} is from another version; delete it to restart the run") from None
        except Exception as e:  # a truncated or foreign file: say so in one line
            raise RunRefused(f"checkpoint {path} is corrupt ({type(e).__name__}); delete it to restart the run") from None
    version = state.get("version") if isinstance(state, dict) else None
    # Version 3 trained every trial on reset seed 0; 4 draws each generation's scenario seeds. On a
    # deterministic problem the two are the same trials, so a version-3 checkpoint of one resumes.
    deterministic = plan is not None and not plan.spec.problem.stochastic
    if version != CHECKPOINT_VERSION and not (version == 3 and deterministic):
        raise RunRefused(f"checkpoint {path} is from another version; delete it to restart the run")
    if plan is not None:
        if state.get("run") != run_fingerprint(plan.doc):
            raise RunRefused(f"checkpoint {path} is of another run than {path.parent / 'run.json'} (another "
                             f"optimiser, seed, problem or budget); delete it to restart the run")
        if state.get("optimizer_class") != _class_path(plan.cls):
            raise RunRefused(f"checkpoint {path} was written by {state.get('optimizer_class')}, not "
                             f"{_class_path(plan.cls)}; delete it to restart the run")
    return state


def _class_path(cls: type) -> str:
    return f"{cls.__module__}:{cls.__qualname__}"


# -- trainers ---------------------------------------------------------------------------------------

RUN_FILES = frozenset({"run.json", "curve.jsonl", "best.json", *CHECKPOINT_FILES.values(), "result.json", "final.json",
                       "failed.txt", "run.lock", SESSIONS_FILE})
"""The harness's own files in a run folder; a trainer's best files must have other names."""


def _make_env(problem: dict[str, Any]) -> gym.Env:
    from ..storage.journal import JournaledEnv  # not .charging, which imports SB3: workers build their envs here

    return JournaledEnv(Problem.from_dict(problem).make_env())


_trainer_cores: int | None = None


def share_trainer_cores(cores: int | None) -> None:
    """The cores this process's trainers lay their environments out on (:func:`vec_env_layout`):
    ``None``, the default, every core the process may use; a comparison's child that runs beside
    N - 1 others sets its share, ``cores // N`` (``compare --concurrent-runs N``), so that two
    PPO runs at once on 2 cores step their environments in their own processes instead of each
    starting a worker for a core the other run is using. Speed only: a layout changes no result
    (:func:`vec_env_layout`)."""
    global _trainer_cores
    if cores is not None and (isinstance(cores, bool) or not isinstance(cores, int) or cores < 1):
        raise ValueError(f"trainer cores must be None or an integer >= 1; got {cores!r}")
    _trainer_cores = cores


def vec_env_layout(n_envs: int, cores: int) -> tuple[int, int]:
    """Where a trainer's ``n_envs`` environments step: ``(in_process, processes)``, how many in
    the trainer's own process and in how many worker processes the rest.

    With more environments than cores, each core steps at most an equal share (``n_envs //
    cores`` here, the rest spread over ``cores - 1`` workers, one more to some when it does not
    divide), and the trainer's process is one of them: it would otherwise wait while the
    workers step (on 2 cores, rl-zoo3's 8 environments step as 4 here and 4 in one worker, not
    4 + 4 in two workers beside a waiting trainer; ``make bench``, *PPO training*). With at
    most one environment a core, one worker process each, as SB3's ``SubprocVecEnv``, the
    layout PPO's runs had before (with 2 environments on 2 cores the trainer then waits for one
    step of physics a step, as it always did). Only speed depends on the layout, never a
    result: an environment returns the same wherever it steps (tests/test_vec_env.py)."""
    cores = max(cores, 1)
    if n_envs <= cores:
        return 0, n_envs
    in_process = n_envs // cores
    return in_process, min(n_envs - in_process, cores - 1)


def _best_files_problem(files: Mapping[Any, Any]) -> str | None:
    """What is wrong with a best's files (plain file names beside ``best.json``, bytes each), or
    None: checked where a plugin offers them and where a checkpoint brings them back."""
    for name, data in files.items():
        if not isinstance(name, str) or Path(name).name != name or name in RUN_FILES or name.startswith(".") \
                or "\\" in name:
            return f"a best file needs a plain file name, not one of {sorted(RUN_FILES)}; got {printable(repr(name))[:80]}"
        if not isinstance(data, bytes):
            return f"file {name!r} must be bytes; got {type(data).__name__}"
    return None


class HarnessTrainingContext(TrainingContext):
    """The harness's side of a :class:`Trainer` run: charged envs and evaluations, the curve, the best."""

    def __init__(self, spec: RunSpec, run_dir: Path, meter: BudgetMeter,
                 checkpoint: Mapping[str, Any] | None = None, fingerprint: tuple[str, str] | None = None,
                 checkpoint_format: str = "pickle") -> None:
        self.problem, self.budget, self.seed, self.run_dir = spec.problem, spec.budget, spec.seed, run_dir
        self._checkpoint_format = checkpoint_format
        self._fingerprint = fingerprint or (None, None)
        self.label, self.meter = spec.label, meter
        self._record = optimizer_record(spec.optimizer)
        saved = checkpoint or {}
        self.curve: list[dict[str, Any]] = list(saved.get("curve", []))
        self.best = _Best()
        self.best.result = saved.get("best_result")
        self.best_doc: dict[str, Any] | None = saved.get("best_doc")
        self.best_files: dict[str, bytes] = dict(saved.get("best_files", {}))
        self._trainer_state = saved.get("trainer")
        self.evaluations: int = saved.get("evaluations", 0)
        """Calls of :meth:`evaluate` so far (they pick each evaluation's scenarios)."""
        self._start = time.perf_counter() - saved.get("wall_seconds", 0.0)
        self._evaluator: SerialEvaluator | None = None
        if checkpoint:  # undo whatever the killed run wrote after its last checkpoint
            self._write_best()
            write_jsonl(run_dir / "curve.jsonl", self.curve)

    @property
    def wall_seconds(self) -> float:
        return time.perf_counter() - self._start

    @property
    def sim_seconds_used(self) -> float:
        return self.meter.used

    def make_vec_env(self, n_envs: int, reward: Mapping[str, float] | None = None) -> Any:
        from stable_baselines3.common.vec_env import DummyVecEnv

        from ..contract.charging import ChargedVecEnv
        from ..trials.vec_env import GroupedSubprocVecEnv

        if isinstance(n_envs, bool) or not isinstance(n_envs, int) or n_envs < 1:
            raise PluginError(f"{self.label}: ctx.make_vec_env(n_envs) needs an integer >= 1; got {n_envs!r}")
        try:
            problem = self.problem.with_reward(**dict(reward or {}))
        except ValueError as e:
            raise PluginError(f"{self.label}: ctx.make_vec_env: {e}") from None
        fns = [functools.partial(_make_env, problem.to_dict()) for _ in range(n_envs)]
        if n_envs == 1:
            vec = DummyVecEnv(fns)
        else:  # each environment's steps bit-identical to SubprocVecEnv's process of its own
            in_process, processes = vec_env_layout(n_envs, _trainer_cores or default_workers())
            vec = GroupedSubprocVecEnv(fns, processes=processes, start_method=process_start_method(),
                                       in_process=in_process)
        return ChargedVecEnv(vec, self.meter, 1.0 / self.problem.control_hz)

    def evaluate(self, controller: Controller) -> EpisodeResult:
        """One evaluation, in this process (a trainer's policy is not sent to workers), charged:
        the mean over the problem's K scenarios, the n-th evaluation meeting the worlds of
        generation n (:mod:`.scenarios`), as an ask/tell optimiser's n-th batch does."""
        if not isinstance(controller, Controller):
            raise PluginError(f"{self.label}: ctx.evaluate() needs a Controller; got {type(controller).__name__}")
        cost = self.problem.evaluation_seconds
        if not self.meter.fits(cost):
            raise BudgetSpent(f"budget spent: {self.meter.used:g} of {self.budget.sim_seconds:g} sim s used, "
                              f"an evaluation costs {cost:g}")
        if self._evaluator is None:
            self._evaluator = SerialEvaluator(self.problem)
        evaluator = self._evaluator
        seeds = scenario_seeds(self.seed, self.evaluations, self.problem.worlds)
        result = evaluate_on_scenarios(evaluator, [controller], self.problem, seeds)[0]
        self.evaluations += 1
        self.meter.charge(result.sim_seconds)
        return result

    def log(self, result: EpisodeResult, **extra: float) -> None:
        if not isinstance(result, EpisodeResult):
            raise PluginError(f"{self.label}: ctx.log() needs the EpisodeResult of ctx.evaluate(); "
                              f"got {type(result).__name__}")
        extra = check_statistics(f"{self.label}: ctx.log()", extra)
        candidates = ([] if result.terminated else [result.fitness]) + ([self.best.result.fitness] if self.best.result else [])
        self.curve.append({"generation": len(self.curve) + 1, "sim_seconds": self.meter.used,
                           "wall_seconds": self.wall_seconds, "best": max(candidates, default=float("nan")),
                           "batch_best": result.fitness, "median": result.fitness, **extra})
        write_jsonl(self.run_dir / "curve.jsonl", self.curve)

    def save_best(self, kind: str, manifest: Mapping[str, Any], result: EpisodeResult,
                  files: Mapping[str, bytes] | None = None) -> bool:
        owner = f"{self.label}: ctx.save_best()"
        if controller_kind(kind) is None:
            raise PluginError(f"{owner}: no loader is registered for controller kind {kind!r}; register one "
                              f"with register_controller_kind({kind!r}, load) so best.json can be replayed")
        if not isinstance(result, EpisodeResult):
            raise PluginError(f"{owner} needs the EpisodeResult of ctx.evaluate(); got {type(result).__name__}")
        files = dict(files or {})
        problem = _best_files_problem(files)
        if problem is not None:
            raise PluginError(f"{owner}: {problem}")
        reserved = sorted(set(manifest) & {"schema_version", "kind", "optimizer", "problem", "result", "body"})
        if reserved:
            raise PluginError(f"{owner}: the manifest may not set {reserved}: the harness writes them")
        if not self.best.offer(result):
            return False
        self.best_files = files
        body = body_of(self.problem)
        self.best_doc = {"schema_version": SCHEMA_VERSION, "kind": kind, "optimizer": self._record,
                         "problem": self.problem.to_dict(), "result": result.to_dict(),
                         **({"body": body} if body is not None else {}), **manifest}
        self._write_best()
        return True

    def _write_best(self) -> None:
        for name, data in self.best_files.items():  # the files first: best.json never names a file not yet there
            write_bytes(self.run_dir / name, data)
        if self.best_doc is not None:
            write_json(self.run_dir / "best.json", self.best_doc)

    def save_checkpoint(self, state: Any) -> None:
        _save_checkpoint(self.run_dir / CHECKPOINT_FILES[self._checkpoint_format], {
            "run": self._fingerprint[0], "optimizer_class": self._fingerprint[1], "trainer": state, "curve": self.curve, "best_result": self.best.result, "best_doc": self.best_doc,
            "best_files": self.best_files, "sim_seconds_used": self.meter.used, "wall_seconds": self.wall_seconds,
            "evaluations": self.evaluations}, plain=self._checkpoint_format == "plain")

    def load_checkpoint(self) -> Any | None:
        return self._trainer_state

    def close(self) -> None:
        if self._evaluator is not None:
            self._evaluator.close()


def _run_trainer(p: Plan, run_dir: Path, *, progress: bool, trust: bool = False) -> RunResult:
    """A trainer saves its state through ``ctx.save_checkpoint`` (PPO: after every update); a
    killed run resumes from the last one, with the harness's counters (budget used, curve,
    best) as they were then, and ends as an uninterrupted run would."""
    spec = p.spec
    checkpoint_format = p.cls.CHECKPOINT_FORMAT
    if checkpoint_format not in CHECKPOINT_FORMATS:
        raise PluginError(f"{spec.label}: CHECKPOINT_FORMAT must be one of {', '.join(CHECKPOINT_FORMATS)}; got "
                          f"{checkpoint_format!r}")
    plain = checkpoint_format == "plain"
    checkpoint = run_dir / CHECKPOINT_FILES[checkpoint_format]
    pickled = run_dir / CHECKPOINT_FILES["pickle"]
    if plain and exists(pickled) and not exists(checkpoint):
        raise RunRefused(f"checkpoint {pickled} is a pickle, and {spec.optimizer}'s checkpoints are plain data "
                         f"({checkpoint.name}), read without unpickling; delete it to restart the run")
    state = _load_checkpoint(checkpoint, p, trust, plain) if exists(checkpoint) else None
    if state is not None:  # its best files are written into the run folder on resume: named as save_best's must be
        files = state.get("best_files", {})
        problem = _best_files_problem(files) if isinstance(files, Mapping) else "its best files are not a mapping"
        if problem is not None:
            raise RunRefused(f"checkpoint {checkpoint}: {problem}; delete it to restart the run")
    trainer = p.build()
    assert isinstance(trainer, Trainer)
    if state is None:
        needed = _min_budget(spec.label, trainer)
        if needed > spec.budget.sim_seconds + 1e-9:
            raise budget_too_small(spec, needed, "its first update")
    used = state["sim_seconds_used"] if state else 0.0
    record_session(run_dir, used)
    bar = _progress_bar(spec, progress)
    bar.update(used)
    ctx = HarnessTrainingContext(spec, run_dir, BudgetMeter(spec.budget, used, bar.update), state,
                                 fingerprint=(run_fingerprint(p.doc), _class_path(p.cls)),
                                 checkpoint_format=checkpoint_format)
    try:
        _plugin(spec.label, "train()", trainer.train, ctx)
    except BudgetSpent:
        pass  # the trainer stepped past its budget and was refused: the run ends where it is
    finally:
        bar.close()
        ctx.close()
    if not ctx.curve:
        raise PluginError(f"{spec.label}: train() returned without logging a point (ctx.log) or offering a "
                          f"best (ctx.save_best)")
    return _finish(spec, run_dir, ctx.best.result, ctx.meter.used, ctx.wall_seconds, len(ctx.curve))


def load_curve(run_dir: Path) -> list[dict[str, Any]]:
    """A run's ``curve.jsonl``: its lines as objects, within the file's size limit (the report
    reads a folder someone sent with the stricter :func:`~.run_files.read_curve`)."""
    return read_jsonl(Path(run_dir) / "curve.jsonl")
