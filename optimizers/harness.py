"""The shared harness: run one optimiser on one seed, compare many, evaluate every best once more.

A run folder holds::

    run.json          everything needed to reproduce the run (optimiser, preset, options, config, problem, budget, seed)
    curve.jsonl       one line per generation: simulated and wall seconds, best-so-far, batch best and median, plugin stats
    best.json         the best controller (JSON; a trainer's manifest pointing at its policy files)
    checkpoint.pkl    the whole state after the last generation or update (the optimiser's + the harness's counters)
    result.json       written last: status, best result, budget used, wall time
    failed.txt        only if the optimiser raised: the traceback

Every file is written atomically. A killed run resumes from ``checkpoint.pkl`` and ends with
exactly the result of an uninterrupted run. An ask/tell run's state is saved after each
``tell``, and a generation cut short is simply asked again, identically, from that state; a
trainer saves its own state (PPO: after every update, environments mid-episode included)
through ``ctx.save_checkpoint``.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import pickle
import statistics
import sys
import time
import traceback
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym

from . import registry
from .api import (SCHEMA_VERSION, AskTellOptimizer, Budget, BudgetSpent, Controller, EpisodeResult, Problem, Trainer,
                  TrainingContext, config_from_dict, controller_document, load_controller, rollout)
from .evaluation import Evaluator, SerialEvaluator, _start_method, make_evaluator
from .results import read_jsonl, write_bytes, write_json, write_jsonl

CHECKPOINT_VERSION = 2  # 2: trainer checkpoints (with the best policy files)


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

    def config(self):
        cls = self.optimizer_class()
        presets: Mapping[str, Mapping[str, Any]] = getattr(cls, "PRESETS", {})
        if self.preset is not None and self.preset not in presets:
            raise ValueError(f"unknown preset {self.preset!r} for optimizer {self.optimizer!r}; "
                             f"available: {sorted(presets) or 'none'}")
        values = {**presets.get(self.preset, {}), **dict(self.options)}
        return config_from_dict(cls.Config, values)

    def check_fitness(self) -> None:
        """A preset made for one fitness (``ga:distance``) refuses a problem with another."""
        wanted = getattr(self.optimizer_class(), "PRESET_FITNESS", {}).get(self.preset)
        if wanted is not None and wanted != self.problem.fitness:
            raise ValueError(f"{self.label} is meant for fitness {wanted!r}, but the problem's is "
                             f"{self.problem.fitness!r}; pass --fitness {wanted}")

    def to_dict(self) -> dict[str, Any]:
        config = self.config()
        return {"optimizer": self.optimizer, "preset": self.preset, "options": dict(self.options),
                "config": _jsonable(dataclasses.asdict(config)), "problem": self.problem.to_dict(),
                "budget_sim_seconds": self.budget.sim_seconds, "seed": self.seed}


def parse_entry(entry: str) -> tuple[str, str | None]:
    """``"ga:annealed"`` -> ("ga", "annealed"); ``"cma"`` -> ("cma", None)."""
    name, _, preset = entry.partition(":")
    return name, preset or None


def _jsonable(x: Any) -> Any:
    return json.loads(json.dumps(x, default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o)))


@dataclass
class RunResult:
    label: str
    seed: int
    run_dir: Path
    status: str  # "done" or "failed"
    best_fitness: float = float("nan")
    best: dict[str, Any] | None = None
    sim_seconds_used: float = 0.0
    wall_seconds: float = 0.0
    generations: int = 0
    error: str | None = None

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["run_dir"] = str(self.run_dir)
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> RunResult:
        return cls(**{**d, "run_dir": Path(d["run_dir"])})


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
    """The best result so far and its controller."""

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
        workers: int | None = None, ray_address: str | None = None, progress: bool = False) -> RunResult:
    """Run one optimiser on one seed into ``run_dir``; resume it if the folder holds a checkpoint.

    ``optimizer`` is a registered name (``"ga"``, ``"ga:annealed"`` with a preset) or a RunSpec.
    Raises whatever the optimiser raises; :func:`compare` turns that into a failed run.
    """
    if isinstance(optimizer, RunSpec):
        spec = optimizer
    else:
        name, entry_preset = parse_entry(optimizer)
        spec = RunSpec(name, problem or Problem(), budget or Budget.parse("smoke"), seed,
                       preset or entry_preset, dict(options or {}))
    run_dir = Path(run_dir)
    own_evaluator = not isinstance(evaluator, Evaluator)
    cls = spec.optimizer_class()
    spec_doc = spec.to_dict()  # checks the preset and options
    spec.check_fitness()
    spec.problem.check()
    created = _claim_run_dir(run_dir, spec_doc)
    finished = run_dir / "result.json"
    if finished.exists():
        try:
            done = RunResult.from_dict(json.loads(finished.read_text()))
        except (json.JSONDecodeError, TypeError, KeyError):
            raise ValueError(f"{finished} is corrupt; delete it to finish the run again") from None
        if done.status == "done":
            return done
    if issubclass(cls, Trainer):
        ev = None
        runner = functools.partial(_run_trainer, cls)
    else:
        ev = make_evaluator(evaluator, spec.problem, workers, ray_address) if own_evaluator else evaluator
        runner = functools.partial(_run_ask_tell, cls, evaluator=ev)
    try:
        return runner(spec, run_dir, progress=progress)
    except BaseException:
        if created and not any((run_dir / f).exists() for f in ("checkpoint.pkl", "curve.jsonl")):
            (run_dir / "run.json").unlink()  # nothing was done: leave the folder free for another run
        raise
    finally:
        if own_evaluator and ev is not None:
            ev.close()


def _check_run_dir(run_dir: Path, spec_doc: dict[str, Any]) -> bool:
    """Whether ``run_dir`` already holds this very run; an error if it holds another one."""
    path = run_dir / "run.json"
    if not path.exists():
        return False
    try:
        existing = json.loads(path.read_text())
    except json.JSONDecodeError:
        raise ValueError(f"{path} is corrupt; remove the folder to start this run afresh") from None
    if existing != spec_doc:
        raise ValueError(f"{run_dir} holds a different run (see its run.json); choose another folder")
    return True


def _claim_run_dir(run_dir: Path, spec_doc: dict[str, Any]) -> bool:
    """Write run.json, or check that the folder already holds this very run; True if written now."""
    if _check_run_dir(run_dir, spec_doc):
        return False
    run_dir.mkdir(parents=True, exist_ok=True)
    write_json(run_dir / "run.json", spec_doc)
    return True


def _progress_bar(spec: RunSpec, enabled: bool):
    from tqdm.auto import tqdm

    return tqdm(total=spec.budget.sim_seconds, unit="sim s", desc=f"{spec.label} seed {spec.seed}",
                disable=not enabled, leave=False, dynamic_ncols=True)


def _run_ask_tell(cls: type[AskTellOptimizer], spec: RunSpec, run_dir: Path, *, evaluator: Evaluator,
                  progress: bool) -> RunResult:
    checkpoint = run_dir / "checkpoint.pkl"
    state = _load_checkpoint(checkpoint) if checkpoint.exists() else None
    if state is None:
        optimizer = cls(spec.config(), spec.problem, spec.seed)
        curve: list[dict[str, Any]] = []
        best, best_doc, used, wall, generation = _Best(), None, 0.0, 0.0, 0
    else:
        optimizer, curve, best, best_doc = state["optimizer"], state["curve"], _Best(), state["best_doc"]
        best.result = state["best_result"]
        used, wall, generation = state["sim_seconds_used"], state["wall_seconds"], state["generation"]
    trial = spec.problem.episode_seconds
    controllers = optimizer.ask()
    if generation == 0 and not BudgetMeter(spec.budget).fits(len(controllers) * trial):
        raise ValueError(f"budget {spec.budget.sim_seconds:g} sim s is too small for one generation of "
                         f"{len(controllers)} trials of {trial:g} s ({len(controllers) * trial:g} sim s)")
    bar = _progress_bar(spec, progress)
    bar.update(used)
    meter = BudgetMeter(spec.budget, used, bar.update)
    start = time.perf_counter() - wall
    try:
        # stop when the optimiser is done, or before a generation that would overspend the budget
        while controllers and meter.fits(len(controllers) * trial):
            results = evaluator.evaluate(controllers)
            meter.charge(sum(r.sim_seconds for r in results))
            fitness = [r.fitness for r in results]
            extra = optimizer.tell(controllers, fitness) or {}
            top = max(range(len(results)), key=lambda i: (results[i].fitness, -i))  # first of the fittest
            if best.offer(results[top]):
                best_doc = controller_document(controllers[top], spec.problem, {"result": results[top].to_dict()})
                write_json(run_dir / "best.json", best_doc)
            generation += 1
            curve.append({"generation": generation, "sim_seconds": meter.used,
                          "wall_seconds": time.perf_counter() - start,
                          "best": best.result.fitness if best.result else float("nan"),
                          "batch_best": max(fitness), "median": statistics.median(fitness),
                          **{k: float(v) for k, v in extra.items()}})
            write_jsonl(run_dir / "curve.jsonl", curve)
            _save_checkpoint(checkpoint, {
                "optimizer": optimizer, "curve": curve, "best_result": best.result, "best_doc": best_doc,
                "sim_seconds_used": meter.used, "wall_seconds": time.perf_counter() - start,
                "generation": generation})
            controllers = optimizer.ask()
    finally:
        bar.close()
    if best_doc is not None:  # a resumed run rewrites what the checkpoint knows, in case a kill cut it
        write_json(run_dir / "best.json", best_doc)
    write_jsonl(run_dir / "curve.jsonl", curve)
    return _finish(spec, run_dir, best.result, meter.used, time.perf_counter() - start, generation)


def _finish(spec: RunSpec, run_dir: Path, best: EpisodeResult | None, used: float, wall: float,
            generations: int) -> RunResult:
    result = RunResult(spec.label, spec.seed, run_dir, "done",
                       best.fitness if best else float("nan"), best.to_dict() if best else None,
                       used, wall, generations)
    write_json(run_dir / "result.json", result.to_dict())
    return result


def _save_checkpoint(path: Path, state: dict[str, Any]) -> None:
    # pickle: a checkpoint is the optimiser's whole live state, read back only by the harness
    # that wrote it. Controllers for people to share are JSON (best.json), never pickles.
    write_bytes(path, pickle.dumps({"version": CHECKPOINT_VERSION, **state}, protocol=pickle.HIGHEST_PROTOCOL))


def _load_checkpoint(path: Path) -> dict[str, Any]:
    try:
        state = pickle.loads(path.read_bytes())
    except Exception as e:  # a truncated or foreign file: say so in one line
        raise ValueError(f"checkpoint {path} is corrupt ({type(e).__name__}); delete it to restart the run") from None
    if not isinstance(state, dict) or state.get("version") != CHECKPOINT_VERSION:
        raise ValueError(f"checkpoint {path} is from another version; delete it to restart the run")
    return state


# -- trainers ---------------------------------------------------------------------------------------

_RUN_FILES = frozenset({"run.json", "curve.jsonl", "best.json", "checkpoint.pkl", "result.json", "final.json",
                        "failed.txt"})


def _make_env(problem: dict[str, Any]) -> gym.Env:
    from .charging import JournaledEnv

    return JournaledEnv(Problem.from_dict(problem).make_env())


class HarnessTrainingContext(TrainingContext):
    """The harness's side of a :class:`Trainer` run: charged envs, uncharged evaluation, the curve."""

    def __init__(self, spec: RunSpec, run_dir: Path, meter: BudgetMeter,
                 checkpoint: Mapping[str, Any] | None = None) -> None:
        self.problem, self.budget, self.seed, self.run_dir = spec.problem, spec.budget, spec.seed, run_dir
        self.meter = meter
        saved = checkpoint or {}
        self.curve: list[dict[str, Any]] = list(saved.get("curve", []))
        self.best = _Best()
        self.best.result = saved.get("best_result")
        self.best_doc: dict[str, Any] | None = saved.get("best_doc")
        self.best_files: dict[str, bytes] = dict(saved.get("best_files", {}))
        self._trainer_state = saved.get("trainer")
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

    def make_vec_env(self, n_envs: int) -> Any:
        from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

        from .charging import ChargedVecEnv

        fns = [functools.partial(_make_env, self.problem.to_dict()) for _ in range(n_envs)]
        vec = DummyVecEnv(fns) if n_envs == 1 else SubprocVecEnv(fns, start_method=_start_method())
        return ChargedVecEnv(vec, self.meter, 1.0 / self.problem.control_hz)

    def evaluate(self, controller: Controller) -> EpisodeResult:
        if self._evaluator is None:
            self._evaluator = SerialEvaluator(self.problem)
        return self._evaluator.evaluate([controller])[0]

    def log(self, result: EpisodeResult, **extra: float) -> None:
        candidates = ([] if result.terminated else [result.fitness]) + ([self.best.result.fitness] if self.best.result else [])
        self.curve.append({"generation": len(self.curve) + 1, "sim_seconds": self.meter.used,
                           "wall_seconds": self.wall_seconds, "best": max(candidates, default=float("nan")),
                           "batch_best": result.fitness, "median": result.fitness,
                           **{k: float(v) for k, v in extra.items()}})
        write_jsonl(self.run_dir / "curve.jsonl", self.curve)

    def save_best(self, kind: str, manifest: Mapping[str, Any], result: EpisodeResult,
                  files: Mapping[str, bytes] | None = None) -> bool:
        files = dict(files or {})
        for name in files:
            if Path(name).name != name or name in _RUN_FILES:
                raise ValueError(f"a best file needs a plain name, not one of {sorted(_RUN_FILES)}; got {name!r}")
        if not self.best.offer(result):
            return False
        self.best_files = files
        self.best_doc = {"schema_version": SCHEMA_VERSION, "kind": kind, "problem": self.problem.to_dict(),
                         "result": result.to_dict(), **manifest}
        self._write_best()
        return True

    def _write_best(self) -> None:
        for name, data in self.best_files.items():  # the files first: best.json never names a file not yet there
            write_bytes(self.run_dir / name, data)
        if self.best_doc is not None:
            write_json(self.run_dir / "best.json", self.best_doc)

    def save_checkpoint(self, state: Any) -> None:
        _save_checkpoint(self.run_dir / "checkpoint.pkl", {
            "trainer": state, "curve": self.curve, "best_result": self.best.result, "best_doc": self.best_doc,
            "best_files": self.best_files, "sim_seconds_used": self.meter.used, "wall_seconds": self.wall_seconds})

    def load_checkpoint(self) -> Any | None:
        return self._trainer_state

    def close(self) -> None:
        if self._evaluator is not None:
            self._evaluator.close()


def _run_trainer(cls: type[Trainer], spec: RunSpec, run_dir: Path, *, progress: bool) -> RunResult:
    """A trainer saves its state through ``ctx.save_checkpoint`` (PPO: after every update); a
    killed run resumes from the last one, with the harness's counters (budget used, curve,
    best) as they were then, and ends as an uninterrupted run would."""
    checkpoint = run_dir / "checkpoint.pkl"
    state = _load_checkpoint(checkpoint) if checkpoint.exists() else None
    used = state["sim_seconds_used"] if state else 0.0
    bar = _progress_bar(spec, progress)
    bar.update(used)
    ctx = HarnessTrainingContext(spec, run_dir, BudgetMeter(spec.budget, used, bar.update), state)
    try:
        cls(spec.config(), spec.problem, spec.seed).train(ctx)
    except BudgetSpent:
        pass  # the trainer stepped past its budget and was refused: the run ends where it is
    finally:
        bar.close()
        ctx.close()
    return _finish(spec, run_dir, ctx.best.result, ctx.meter.used, ctx.wall_seconds, len(ctx.curve))


# -- comparisons --------------------------------------------------------------------------------------

@dataclass
class Comparison:
    runs: list[RunResult]
    final: dict[str, dict[str, Any]]  # run folder name -> final evaluation
    out_dir: Path

    @property
    def failed(self) -> list[RunResult]:
        return [r for r in self.runs if r.status != "done"]


PERTURBATION_RAD = 1e-3
"""rad of uniform noise on the starting joint angles in the perturbed replays of the final evaluation."""


def final_evaluation(run_dir: Path, problem: Problem, episodes: int = 1, perturbed: int = 3) -> dict[str, Any]:
    """The one protocol every optimiser's best is judged by, charged to no budget.

    ``best.json`` is run for ``episodes`` trials of ``problem`` (reset seeds 0, 1, ...; the
    env is deterministic, so with no reset noise one trial is the whole story), averaged:
    ``fitness``, ``distance``, ``energy``, ``efficiency``. Then ``perturbed`` more trials start
    from joint angles off by up to ``PERTURBATION_RAD`` (seeds 1, 2, ...): an open-loop gait
    evolved on one exact trajectory can lose most of its distance to such a nudge, and
    ``perturbed_fitness`` / ``perturbed_distance`` (medians) say how much of it is robust.
    """
    controller, made_for = load_controller(run_dir / "best.json")
    if _jsonable(made_for.to_dict()) != _jsonable(problem.to_dict()):
        raise ValueError(f"{run_dir}/best.json was made for another problem: {made_for} != {problem}")
    noisy = dataclasses.replace(problem, env_kwargs={**problem.env_kwargs, "reset_noise_scale": PERTURBATION_RAD})
    out: dict[str, Any] = {}
    for prob, seeds, prefix, mean in ((problem, range(episodes), "", statistics.fmean),
                                      (noisy, range(1, perturbed + 1), "perturbed_", statistics.median)):
        if not seeds:
            continue
        env = prob.make_env()
        try:
            results = [rollout(env, controller, prob, seed=i) for i in seeds]
        finally:
            env.close()
        for key in ("fitness", "distance", "energy", "efficiency"):
            if not prefix or key in ("fitness", "distance"):
                out[prefix + key] = mean(getattr(r, key) for r in results)
    return out | {"episodes": episodes, "perturbed_episodes": perturbed}


def compare(entries: Sequence[str], problem: Problem, budget: Budget, seeds: Sequence[int],
            out_dir: str | Path, *, options: Mapping[str, Mapping[str, Any]] | None = None,
            evaluator: str = "process", workers: int | None = None, ray_address: str | None = None,
            final_episodes: int = 1, progress: bool = False) -> Comparison:
    """Every entry (``"ga"``, ``"ga:annealed"``, ``"cma"``, ...) x every seed on one problem and
    budget, each into ``out_dir/<entry>-seed<seed>``; then the final evaluation of every best, a
    summary table (Markdown + CSV) and a curve plot. A run that raises is marked failed (its
    traceback in ``failed.txt``) and the others go on. Finished runs are reused on a rerun."""
    from tqdm.auto import tqdm

    out_dir = Path(out_dir)
    specs = []
    for entry in entries:
        name, preset = parse_entry(entry)
        spec = RunSpec(name, problem, budget, 0, preset, dict((options or {}).get(entry, {})))
        spec.config()  # an unknown optimiser, preset or option fails here, before any run starts
        spec.check_fitness()
        specs += [dataclasses.replace(spec, seed=s) for s in seeds]
    problem.check()
    for spec in specs:  # a folder holding another run is refused before anything is overwritten
        _check_run_dir(out_dir / run_folder_name(spec), spec.to_dict())
    needs_evaluator = any(issubclass(s.optimizer_class(), AskTellOptimizer) for s in specs)
    shared = None
    runs, final = [], {}
    try:
        for spec in tqdm(specs, desc="runs", disable=not progress, dynamic_ncols=True):
            run_dir = out_dir / run_folder_name(spec)
            if needs_evaluator and shared is None:
                shared = make_evaluator(evaluator, problem, workers, ray_address)
            try:
                result = run(spec, run_dir=run_dir, evaluator=shared or "serial", progress=progress)
                if (run_dir / "best.json").exists():
                    final[run_dir.name] = final_evaluation(run_dir, problem, final_episodes)
                    write_json(run_dir / "final.json", final[run_dir.name])
            except Exception:
                result = _mark_failed(spec, run_dir, traceback.format_exc())
                final.pop(run_dir.name, None)
                if shared is not None:  # a broken worker must not fail the runs after this one
                    shared.close()
                    shared = None
            runs.append(result)
    finally:
        if shared is not None:
            shared.close()
    comparison = Comparison(runs, final, out_dir)
    _report(comparison, f"{problem.fitness} over simulated time, {len(seeds)} seed(s)")
    return comparison


def summarize(out_dir: str | Path) -> tuple[Comparison, list[str]]:
    """The table and the plot of a comparison folder's finished runs, running nothing (a look
    at a comparison still under way, or at one whose runs came from several machines).
    Returns the comparison and the names of the unfinished run folders, which are left out."""
    out_dir = Path(out_dir)
    run_dirs = sorted(p for p in out_dir.iterdir() if (p / "run.json").exists()) if out_dir.is_dir() else []
    if not run_dirs:
        raise ValueError(f"{out_dir} holds no run folders (folders with a run.json)")
    runs, final, unfinished, problems = [], {}, [], []
    for run_dir in run_dirs:
        try:
            problem = Problem.from_dict(json.loads((run_dir / "run.json").read_text())["problem"])
            if not (run_dir / "result.json").exists():
                unfinished.append(run_dir.name)
                continue
            result = dataclasses.replace(RunResult.from_dict(json.loads((run_dir / "result.json").read_text())),
                                         run_dir=run_dir)
            if result.status == "done" and (run_dir / "best.json").exists():
                if (run_dir / "final.json").exists():
                    final[run_dir.name] = json.loads((run_dir / "final.json").read_text())
                else:
                    final[run_dir.name] = final_evaluation(run_dir, problem)
                    write_json(run_dir / "final.json", final[run_dir.name])
        except (json.JSONDecodeError, KeyError, TypeError) as e:
            raise ValueError(f"{run_dir} holds a corrupt file ({type(e).__name__}: {e})") from None
        problems.append(problem)
        runs.append(result)
    if any(p != problems[0] for p in problems):
        raise ValueError(f"{out_dir} holds runs of different problems; a table compares runs of one")
    comparison = Comparison(runs, final, out_dir)
    _report(comparison, f"{problems[0].fitness if problems else 'fitness'} over simulated time, finished runs")
    return comparison, unfinished


def _report(comparison: Comparison, title: str) -> None:
    from .report import plot_curves, write_summary

    write_summary(comparison)
    plot_curves([r.run_dir for r in comparison.runs if r.status == "done"], comparison.out_dir / "curves.png",
                title=title)


def run_folder_name(spec: RunSpec) -> str:
    return f"{spec.label.replace(':', '-')}-seed{spec.seed}"


def _mark_failed(spec: RunSpec, run_dir: Path, tb: str) -> RunResult:
    run_dir.mkdir(parents=True, exist_ok=True)
    write_bytes(run_dir / "failed.txt", tb.encode())
    last = tb.strip().splitlines()[-1] if tb.strip() else "unknown error"
    result = RunResult(spec.label, spec.seed, run_dir, "failed", error=last)
    write_json(run_dir / "result.json", result.to_dict())
    print(f"run {run_dir.name} failed: {last} (traceback in {run_dir / 'failed.txt'})", file=sys.stderr)
    return result


def load_curve(run_dir: Path) -> list[dict[str, Any]]:
    return read_jsonl(Path(run_dir) / "curve.jsonl")
