"""The tuning rule: every method gets the same small, charged sweep, chosen by a stated rule
(docs/fairness.md; the rule's knobs, grids and bounds per method: :mod:`.fairness`).

A sweep runs one optimiser entry with each setting of a small grid of its options, on the
comparison's problem, for ``seeds`` seeds at a small budget, each setting into a compare folder
of its own (``out/NN-key=value/``, with its table and report). Every trial of every run is
charged like any other and the sweep's total simulated seconds are reported beside the choice.

**Settings.** By default every combination of the grid's values, in the order given (put the
default first). With ``coordinate``, one knob at a time in the grid's order: a pass over knob
k runs its values with the knobs before it at their chosen values and the knobs after it left
at the entry's defaults; a pass after the first starts from the previous pass's choice, which
is knob k at its default, so the first value of every grid after the first must be the entry's
default (that setting is not run twice).

**Extension.** For a knob given in ``extend`` with its bounds ``(low, high)``, a chosen value
at the edge of the values tried is not a bracketed optimum: the next doubling beyond the
largest value (or halving below the smallest) is added and run, and the choice made again,
until the chosen value lies strictly inside the values tried or the next value would pass
its bound (:func:`next_value`; integers halve by floor division). With every combination, each
extended knob grows its values and every new combination runs.

**The rule.** The chosen setting (of a pass, and of the sweep) is the one with the highest
median final fitness over its seeds (the statistic the comparison tables lead with), among
the settings whose runs all finished with a finite fitness; a tie goes to the setting
earlier in the grid (a pass's default first, the grid's values next, the extension's last),
so a sweep that finds nothing better keeps the default. The sweep's optimiser seeds start at
:data:`SWEEP_SEED_BASE`, apart from a comparison's 0, 1, 2, ..., and its final evaluations draw
their worlds from :data:`~optimizers.common.trials.robustness.VALIDATION_SEED_BASE`, apart from the
comparison's (on the paper's deterministic problem every trial is the same world anyway):
tuning never chooses on the runs or the worlds the verdict is measured on.

It writes ``out/sweep.json`` and ``out/sweep.md`` (every setting, its runs, median [IQR] and
IQM of the final fitness, simulated seconds used; each pass, its values and why it stopped;
the choice and the options to pass to ``compare``). A rerun reuses every finished run, like
``compare``, and so takes the same extensions again for free.
"""

from __future__ import annotations

import itertools
import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..contract.problem import Budget, Problem
from ..reporting.intervals import iqm_intervals
from ..storage.records import Comparison
from ..storage.results import write_json, write_text
from ..storage.run_files import check_real_dir, read_json
from ..trials.robustness import VALIDATION_SEED_BASE
from .concurrent import check_concurrent_runs
from .runner import RunSpec, parse_entry, plan

SWEEP_SEED_BASE = 100
"""A sweep's seeds are 100, 101, ...: never a comparison's (0, 1, 2, ...)."""
SWEEP_SUITE_EPISODES = 1
"""Episodes per drawing robustness condition in a sweep's final evaluations (the choice reads
only the nominal fitness; one episode keeps the suite's check that the best runs)."""


@dataclass
class SweepResult:
    entry: str
    settings: list[dict[str, Any]]
    rows: list[dict[str, Any]]
    chosen: int | None
    """Index of the chosen setting in ``settings``; None if no setting finished all its runs."""
    sim_seconds: float
    out_dir: Path
    passes: list[dict[str, Any]] = field(default_factory=list)
    """Each pass (one, of every combination; with ``coordinate``, one a knob): its ``knobs``, the
    ``values`` tried (the extension's appended), the ``settings`` (indices) it chose among, its
    ``chosen`` index and, per extended knob, why it stopped (``"interior"``, ``"bound"``)."""
    coordinate: bool = False
    extend: dict[str, tuple[float, float]] = field(default_factory=dict)

    @property
    def chosen_options(self) -> dict[str, Any] | None:
        """The chosen setting's options: the knobs its pass and the passes before it set (a knob
        left at the entry's default is not named)."""
        return None if self.chosen is None else dict(self.settings[self.chosen])


def grid_settings(grid: Mapping[str, Sequence[Any]]) -> list[dict[str, Any]]:
    """Every combination of the grid's values, the first value of each key first."""
    if not grid:
        raise ValueError("a sweep needs at least one option with values, e.g. --grid sigma0=[0.15,0.3,0.6]")
    for key, values in grid.items():
        if isinstance(values, (str, bytes)) or not isinstance(values, Sequence) or len(values) < 1:
            raise ValueError(f"sweep option {key!r} needs a list of values, e.g. {key}=[0.1,0.2]; got {values!r}")
        if len({json.dumps(v, sort_keys=True) for v in values}) != len(values):
            raise ValueError(f"sweep option {key!r} lists a value twice: {list(values)!r}")
    keys = list(grid)
    return [dict(zip(keys, combo)) for combo in itertools.product(*(grid[k] for k in keys))]


def setting_folder(index: int, setting: Mapping[str, Any]) -> str:
    """``03-sigma0=0.6``: the setting's place in the grid and its values, safe as a folder name."""
    text = ",".join(f"{k}={json.dumps(v) if not isinstance(v, str) else v}" for k, v in setting.items())
    return f"{index:02d}-" + re.sub(r"[^A-Za-z0-9_.=,+-]", "_", text)[:120]


def _median_iqr(values: Sequence[float]) -> tuple[float, float, float]:
    if not values:
        return math.nan, math.nan, math.nan
    q1, med, q3 = np.percentile(values, [25, 50, 75])
    return float(med), float(q1), float(q3)


Bounds = tuple[float, float]
"""``(low, high)``: the values an extended knob may take, both included."""


def _numeric(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def next_value(values: Sequence[float], chosen: float, bounds: Bounds) -> tuple[float | None, str]:
    """The value an extension adds after ``chosen`` was chosen among ``values``, and why:
    ``(2 x largest, "edge")`` when ``chosen`` is the largest, ``(smallest / 2, "edge")`` when it
    is the smallest (integers: ``smallest // 2``), ``(None, "interior")`` when it lies strictly
    inside, ``(None, "bound")`` when that value would pass ``bounds`` (or repeat one, as an
    integer halving can)."""
    if chosen not in values:
        raise ValueError(f"{chosen!r} is not one of the values tried, {list(values)!r}")
    low, high = bounds
    if min(values) < chosen < max(values):
        return None, "interior"
    integer = all(isinstance(v, int) and not isinstance(v, bool) for v in values)
    if chosen == max(values):
        candidate = chosen * 2
    else:
        candidate = chosen // 2 if integer else chosen / 2
    if not low <= candidate <= high or candidate in values:
        return None, "bound"
    return candidate, "edge"


def check_extension(grid: Mapping[str, Sequence[Any]], extend: Mapping[str, Bounds]) -> None:
    """ValueError unless every extended knob is in the grid with 2 or more positive numbers
    inside its bounds ``(low, high)``, 0 < low <= high."""
    for key, bounds in extend.items():
        if key not in grid:
            raise ValueError(f"--extend {key}: {key} is not in the grid ({', '.join(grid)})")
        if isinstance(bounds, (str, bytes)) or not isinstance(bounds, Sequence) or len(bounds) != 2 \
                or not all(_numeric(b) for b in bounds) or not 0 < bounds[0] <= bounds[1]:
            raise ValueError(f"--extend {key} needs its bounds [low, high] with 0 < low <= high, e.g. "
                             f"{key}=[0.01,1.0]; got {bounds!r}")
        values = list(grid[key])
        if len(values) < 2 or not all(_numeric(v) and v > 0 for v in values):
            raise ValueError(f"an extended knob needs 2 or more positive numbers in its grid (an edge to "
                             f"extend from); {key} has {values!r}")
        outside = [v for v in values if not bounds[0] <= v <= bounds[1]]
        if outside:
            raise ValueError(f"{key}'s grid has {outside} outside its bounds {list(bounds)}")


class _Runs:
    """The sweep's settings, each run once (by its options) into its own folder, in the order first asked for."""

    def __init__(self, entry: str, problem: Problem, budget: Budget, seeds: list[int], out_dir: Path,
                 base: dict[str, Any], compare_kwargs: dict[str, Any]) -> None:
        self.entry, self.problem, self.budget, self.seeds, self.out_dir = entry, problem, budget, seeds, out_dir
        self.base, self.compare_kwargs = base, compare_kwargs
        self.settings: list[dict[str, Any]] = []
        self.rows: list[dict[str, Any]] = []
        self.spent = 0.0

    def check(self, setting: Mapping[str, Any]) -> None:
        name, preset = parse_entry(self.entry)
        for s in self.seeds:
            plan(RunSpec(name, self.problem, self.budget, s, preset, {**self.base, **setting}))

    def index(self, setting: Mapping[str, Any]) -> int:
        """The setting's place in the sweep, its runs made (or reused from their folders) first."""
        from .comparison import compare

        key = json.dumps(dict(setting), sort_keys=True)
        for i, known in enumerate(self.settings):
            if json.dumps(known, sort_keys=True) == key:
                return i
        self.check(setting)
        i = len(self.settings)
        folder = self.out_dir / setting_folder(i, setting)
        check_real_dir(folder)  # a setting's folder is found inside the sweep's: never through a link
        comparison: Comparison = compare([self.entry], self.problem, self.budget, self.seeds, folder,
                                         options={self.entry: {**self.base, **setting}},
                                         final_seed_base=VALIDATION_SEED_BASE, **self.compare_kwargs)
        done = [r for r in comparison.runs if r.status == "done" and r.run_dir.name in comparison.final]
        scores = [float(comparison.final[r.run_dir.name]["fitness"]) for r in done]
        done = [r for r, f in zip(done, scores) if math.isfinite(f)]
        scores = [f for f in scores if math.isfinite(f)]
        used = sum(r.sim_seconds_used for r in comparison.runs)
        self.spent += used
        med, q1, q3 = _median_iqr(scores)
        iqm = iqm_intervals({"x": scores})["x"]
        self.settings.append(dict(setting))
        self.rows.append({"setting": dict(setting), "folder": folder.name, "runs": len(comparison.runs),
                          "failed": len(comparison.runs) - len(done), "fitness": scores,
                          "fitness_median": med, "fitness_q1": q1, "fitness_q3": q3,
                          "fitness_iqm": iqm.value, "fitness_iqm_low": iqm.low, "fitness_iqm_high": iqm.high,
                          "sim_seconds": used})
        return i

    def choose(self, indices: Sequence[int]) -> int | None:
        """The rule among ``indices``: the highest median, ties to the one listed first; None if none finished."""
        eligible = [(p, i) for p, i in enumerate(indices) if self.rows[i]["failed"] == 0 and self.rows[i]["fitness"]]
        if not eligible:
            return None
        return max(eligible, key=lambda pi: (self.rows[pi[1]]["fitness_median"], -pi[0]))[1]


def sweep(entry: str, grid: Mapping[str, Sequence[Any]], problem: Problem, budget: Budget, seeds: int,
          out_dir: str | Path, *, base_options: Mapping[str, Any] | None = None,
          extend: Mapping[str, Bounds] | None = None, coordinate: bool = False, evaluator: str = "process",
          workers: int | None = None, ray_address: str | None = None, progress: bool = False,
          suite_episodes: int = SWEEP_SUITE_EPISODES, trust_checkpoint: bool = False,
          concurrent_runs: int = 1) -> SweepResult:
    """Run ``entry`` with the settings of ``grid`` (on top of ``base_options``; every combination,
    or with ``coordinate`` one knob at a time), extended past a chosen edge value for the knobs of
    ``extend`` within their bounds, for ``seeds`` seeds from :data:`SWEEP_SEED_BASE`, and choose
    by the module's rule. Every setting of the grid is checked before any runs (an unknown
    option, a bad value: one line), and every added one before it runs. ``concurrent_runs``: a
    setting's seeds run that many at a time (:func:`~.comparison.compare`'s); the settings still
    run one after another, each next one decided from complete settings only."""
    check_concurrent_runs(concurrent_runs)
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise ValueError(f"a sweep needs seeds >= 1; got {seeds!r}")
    settings = grid_settings(grid)
    check_extension(grid, extend or {})
    bounds: dict[str, Bounds] = {k: (v[0], v[1]) for k, v in (extend or {}).items()}
    runs = _Runs(entry, problem, budget, [SWEEP_SEED_BASE + i for i in range(seeds)], Path(out_dir),
                 dict(base_options or {}),
                 {"evaluator": evaluator, "workers": workers, "ray_address": ray_address, "progress": progress,
                  "trust_checkpoint": trust_checkpoint, "suite_episodes": suite_episodes,
                  "concurrent_runs": concurrent_runs})
    for setting in settings:  # every setting of the grid parses before anything runs
        runs.check(setting)
    passes: list[dict[str, Any]] = []
    chosen: int | None = None
    if not coordinate:
        values = {k: list(v) for k, v in grid.items()}
        while True:
            indices = [runs.index(s) for s in grid_settings(values)]
            chosen = runs.choose(indices)
            stops, grew = {}, False
            for key, bound in bounds.items():
                if chosen is None:
                    break
                value, stops[key] = next_value(values[key], runs.settings[chosen][key], bound)
                if value is not None:
                    values[key].append(value)
                    grew = True
            if not grew:
                break
        passes.append({"knobs": list(grid), "values": values, "settings": indices, "chosen": chosen,
                       "stopped": stops})
    else:
        fixed: dict[str, Any] = {}
        for key in grid:
            values = list(grid[key])
            while True:
                indices = [chosen if j == 0 and chosen is not None else runs.index({**fixed, key: v})
                           for j, v in enumerate(values)]
                picked = runs.choose(indices)
                stop = None
                if picked is None or key not in bounds:
                    break
                value, stop = next_value(values, values[indices.index(picked)], bounds[key])
                if value is None:
                    break
                values.append(value)
            passes.append({"knobs": [key], "values": {key: values}, "settings": indices, "chosen": picked,
                           "stopped": {} if stop is None else {key: stop}})
            chosen = picked
            if chosen is None:
                break
            fixed = {**fixed, key: values[indices.index(chosen)]}
    result = SweepResult(entry, runs.settings, runs.rows, chosen, runs.spent, Path(out_dir), passes, coordinate, bounds)
    _write(result, problem, budget, runs.seeds, runs.base)
    return result


def _fmt(x: float) -> str:
    return "-" if x != x else f"{x:.4g}"


def _write(result: SweepResult, problem: Problem, budget: Budget, seeds: list[int], base: dict[str, Any]) -> None:
    chosen = result.chosen_options
    write_json(result.out_dir / "sweep.json", {
        "entry": result.entry, "base_options": base, "problem": problem.to_dict(),
        "budget_sim_seconds": budget.sim_seconds, "seeds": seeds,
        "rule": "highest median final fitness over seeds, among settings whose runs all finished with a "
                "finite fitness; ties to the setting earlier in the grid",
        "final_seed_base": VALIDATION_SEED_BASE,
        "mode": "coordinate" if result.coordinate else "grid",
        "extend": {k: list(v) for k, v in result.extend.items()},
        "passes": result.passes,
        "settings": result.rows, "chosen": result.chosen, "chosen_options": chosen,
        "sim_seconds_total": result.sim_seconds})
    lines = [f"Sweep of {result.entry}: {len(result.settings)} setting(s) x {len(seeds)} seed(s) "
             f"({', '.join(map(str, seeds))}) at {budget.sim_seconds:g} sim s a run; "
             f"{result.sim_seconds:g} sim s charged in all.", "",
             "| setting | runs (failed) | final fitness, median [IQR] | IQM [95% CI] | sim s used | chosen |",
             "|---|---|---|---|---|---|"]
    for i, r in enumerate(result.rows):
        text = ", ".join(f"{k}={v}" for k, v in r["setting"].items())
        ci = "" if r["fitness_iqm_low"] != r["fitness_iqm_low"] else \
            f" [{_fmt(r['fitness_iqm_low'])}, {_fmt(r['fitness_iqm_high'])}]"
        lines.append(f"| {text} | {r['runs']} ({r['failed']}) | {_fmt(r['fitness_median'])} "
                     f"[{_fmt(r['fitness_q1'])}, {_fmt(r['fitness_q3'])}] | {_fmt(r['fitness_iqm'])}{ci} "
                     f"| {r['sim_seconds']:g} | {'yes' if i == result.chosen else ''} |")
    lines.append("")
    lines += _pass_lines(result)
    if chosen is None:
        lines.append("No setting finished all its runs: nothing is chosen.")
    else:
        lines.append("Rule: the highest median final fitness over the seeds, among settings whose runs all "
                     "finished; a tie goes to the earlier setting. Chosen, for compare's TOML:")
        lines += ["", "```toml", *_toml_table(result.entry, {**base, **chosen}), "```"]
    write_text(result.out_dir / "sweep.md", "\n".join(lines) + "\n")


def _pass_lines(result: SweepResult) -> list[str]:
    """A line per pass: its knobs, the values tried, the choice and why its extension stopped."""
    if not result.extend and not result.coordinate:
        return []
    why = {"interior": "interior: it lies inside the values tried", "edge": "at an edge, not extended",
           "bound": "at its bound: the next halving or doubling would pass it"}
    lines = [("One knob at a time" if result.coordinate else "Every combination")
             + (", extended past a chosen edge value within its bounds (" +
                "; ".join(f"{k} {v[0]:g} to {v[1]:g}" for k, v in result.extend.items()) + ")"
                if result.extend else "") + ":", ""]
    for n, p in enumerate(result.passes, 1):
        values = "; ".join(f"{k} = {', '.join(f'{v:g}' if _numeric(v) else str(v) for v in vs)}"
                           for k, vs in p["values"].items())
        if p["chosen"] is None:
            lines.append(f"{n}. {values}: nothing chosen (no setting finished all its runs).")
            continue
        chosen = result.settings[p["chosen"]]
        picks = []
        for k, vs in p["values"].items():
            value = chosen.get(k, vs[0])
            stop = p["stopped"].get(k)
            picks.append(f"{k} = {value:g}" if _numeric(value) else f"{k} = {value}")
            if stop is not None:
                picks[-1] += f" ({why[stop]})"
            elif k not in result.extend:
                picks[-1] += " (not extended)"
        lines.append(f"{n}. {values}: chose {', '.join(picks)}.")
    return lines + [""]


def _toml_value(value: Any) -> str | None:
    """``value`` in TOML, or None if TOML has no form for it (None, NaN, infinities, tables)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int) or (isinstance(value, float) and math.isfinite(value)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a TOML basic string
    if isinstance(value, (list, tuple)):
        items = [_toml_value(v) for v in value]
        return None if None in items else "[" + ", ".join(items) + "]"  # type: ignore[arg-type]
    return None


def _toml_table(entry: str, options: Mapping[str, Any], strict: bool = False) -> list[str]:
    """``[options."entry"]`` and one ``key = value`` line per option. An option TOML cannot
    hold (``None``, say) is a comment naming the flag that gives it, or with ``strict`` an error."""
    lines = [f'[options."{entry}"]']
    for key, value in options.items():
        text = _toml_value(value)
        if text is None:
            flag = f"--option {entry}.{key}={json.dumps(value)}"
            if strict:
                raise ValueError(f"option {key}={value!r} of {entry} has no TOML form; give it on the command line "
                                 f"({flag})")
            lines.append(f"# {key}: no TOML form; give {flag}")
        else:
            lines.append(f"{key} = {text}")
    return lines


def tuned_toml(sweep_files: Sequence[str | Path]) -> str:
    """compare's TOML of the settings that sweeps chose (each ``sweep.json``'s entry and its
    chosen options over its base ones): the tuned settings of the fairness rule, for
    ``compare --config``. A sweep that chose nothing, or two sweeps of one entry, is an error."""
    tables, entries = [], set()
    for file in sweep_files:
        try:
            doc = read_json(Path(file))
            entry, chosen, base = doc["entry"], doc["chosen_options"], doc.get("base_options") or {}
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise ValueError(f"{file}: not a sweep.json ({type(e).__name__}: {e})") from None
        if chosen is None:
            raise ValueError(f"{file}: the sweep of {entry} chose nothing (no setting finished all its runs)")
        if entry in entries:
            raise ValueError(f"{file}: a second sweep of {entry}; give one per entry")
        entries.add(entry)
        try:
            table = _toml_table(entry, {**base, **chosen}, strict=True)
        except ValueError as e:
            raise ValueError(f"{file}: {e}") from None
        tables.append("\n".join([f"# {file}: chosen by the rule in its sweep.md", *table]))
    return "\n\n".join(tables) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m optimizers.common.running.sweep SWEEP.json ...``: print :func:`tuned_toml` of them."""
    import argparse
    import sys

    parser = argparse.ArgumentParser(prog="python -m optimizers.common.running.sweep",
                                     description="compare's TOML of the settings that finished sweeps chose")
    parser.add_argument("sweeps", nargs="+", type=Path, help="sweep.json files, one per optimiser entry")
    args = parser.parse_args(argv)
    try:
        sys.stdout.write(tuned_toml(args.sweeps))
    except ValueError as e:
        parser.error(str(e))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
