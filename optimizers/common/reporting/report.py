"""What a comparison shows: the summary table (Markdown, CSV and JSON) with interval
statistics (:mod:`.intervals`), the curve plot and the performance profile plot; the HTML
report is :mod:`.report_page`."""

from __future__ import annotations

import csv
import io
import json
import math
import warnings
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..contract.problem import DIVERGED_FITNESS, Problem
from ..storage.records import SESSIONS_FILE, Comparison, read_sessions
from ..storage.results import write_bytes, write_text
from ..storage.run_files import exists, printable, read_curve, read_run_spec, read_transfer
from ..trials.robustness import CONDITIONS
from .intervals import (CONFIDENCE, SIGNIFICANCE, improvement_intervals, iqm_intervals, performance_profiles,
                        profile_thresholds, separations, smallest_p)

COLUMNS = ("fitness", "distance", "energy")
"""The final evaluation's measures of the problem itself."""
ROBUSTNESS_COLUMNS = (*(f"suite_{c}" for c in CONDITIONS), "robust_fitness", "retention")
"""The robustness suite's (:mod:`.robustness`): each condition's fitness (``nominal`` included:
on a varied problem it differs from the final fitness), the robust fitness (the median of the
others) and the retention (robust / nominal)."""


def _final_value(final: dict[str, Any], key: str) -> float | None:
    if key.startswith("suite_"):
        value = final.get("suite", {}).get(key[len("suite_"):], {}).get("fitness")
    else:
        value = final.get(key)
    return None if value is None else float(value)


def _median_iqr(values: Sequence[float]) -> tuple[float, float, float]:
    if not values:
        return (float("nan"),) * 3
    q1, med, q3 = np.percentile(values, [25, 50, 75])
    return float(med), float(q1), float(q3)


def transfers(comparison: Comparison) -> dict[str, dict[str, dict[str, Any]]]:
    """Each finished run's ``transfer.json`` (:mod:`.transfer`), by run folder name: {engine: measures}."""
    return {r.run_dir.name: read_transfer(r.run_dir) for r in comparison.runs
            if r.status == "done" and exists(r.run_dir / "transfer.json")}


def transfer_engines(comparison: Comparison) -> list[str]:
    return sorted({engine for t in transfers(comparison).values() for engine in t})


def final_scores(comparison: Comparison) -> dict[str, list[float]]:
    """Per optimiser entry, the final fitness of each of its finished runs (in run order)."""
    scores: dict[str, list[float]] = {}
    for r in comparison.runs:
        scores.setdefault(r.label, [])
        if r.status == "done" and r.run_dir.name in comparison.final:
            value = _final_value(comparison.final[r.run_dir.name], "fitness")
            if value is not None and value == value:
                scores[r.label].append(value)
    return scores


def summary_rows(comparison: Comparison) -> list[dict[str, Any]]:
    """One row per optimiser entry: median and interquartile range over seeds of the final
    evaluation's fitness, distance and energy (and of the robustness suite's measures), the
    final fitness's interquartile mean with its 95 % bootstrap interval, the probability of
    improving on each other entry with its interval (:mod:`.intervals`), and the median budget
    used and wall time."""
    by_label: dict[str, list] = defaultdict(list)
    for r in comparison.runs:
        by_label[r.label].append(r)
    scores = final_scores(comparison)
    iqms, improvements = iqm_intervals(scores), improvement_intervals(scores)
    moved = transfers(comparison)  # every run's transfer.json, read once for all rows
    engines = sorted({engine for t in moved.values() for engine in t})
    rows = []
    for label, runs in by_label.items():
        done = [r for r in runs if r.status == "done" and r.run_dir.name in comparison.final]
        row: dict[str, Any] = {"optimizer": label, "runs": len(runs), "failed": len(runs) - len(done)}
        for key in COLUMNS + ROBUSTNESS_COLUMNS:
            values = [_final_value(comparison.final[r.run_dir.name], key) for r in done]
            med, q1, q3 = _median_iqr([v for v in values if v is not None and v == v])
            row |= {f"{key}_median": med, f"{key}_q1": q1, f"{key}_q3": q3}
        iqm = iqms[label]
        row |= {"fitness_iqm": iqm.value, "fitness_iqm_low": iqm.low, "fitness_iqm_high": iqm.high}
        row["sim_seconds_median"] = _median_iqr([r.sim_seconds_used for r in done])[0]
        row["wall_seconds_median"] = _median_iqr([r.wall_seconds for r in done])[0]
        for key in cross_engine_keys(comparison):
            values = [_cross_value(comparison.final[r.run_dir.name], key) for r in done]
            med, q1, q3 = _median_iqr([v for v in values if v is not None and v == v])
            row |= {f"{key}_median": med, f"{key}_q1": q1, f"{key}_q3": q3}
        for engine in engines:
            for key in ("fitness", "kept"):
                values = [float(moved[r.run_dir.name][engine][key]) for r in done
                          if engine in moved.get(r.run_dir.name, {})]
                med, q1, q3 = _median_iqr([v for v in values if v == v])
                row |= {f"transfer_{engine}_{key}_median": med, f"transfer_{engine}_{key}_q1": q1,
                        f"transfer_{engine}_{key}_q3": q3}
        for other in by_label:
            if (label, other) in improvements:
                p = improvements[label, other]
                row |= {f"p_improvement_over_{other}": p.value, f"p_improvement_over_{other}_low": p.low,
                        f"p_improvement_over_{other}_high": p.high}
        rows.append(row)
    return rows


CROSS_ENGINE_MEASURES = (("fitness", "final fitness"), ("robust_fitness", "robust fitness"))
"""A cross-engine run's per-engine measures in the summary (``final.json``'s ``engines``): the
final trials' fitness and the suite's robust fitness, in each engine."""
CROSS_ENGINE_RETENTIONS = (("transfer", "final"), ("robust_transfer", "robust"))
"""Its retentions both ways (``final.json``'s ``transfer`` and ``robust_transfer``,
:func:`~optimizers.common.trials.cross_engine_final.retention_both_ways`): the lower engine's
measure over the higher's, for the final fitness and the robust fitness."""


def cross_engine_keys(comparison: Comparison) -> list[str]:
    """The summary row keys of the cross-engine runs' per-engine measures and retentions both
    ways, ``engine_ENGINE_MEASURE`` and ``both_ways_KIND`` (none when no run trained across engines)."""
    engines = list(dict.fromkeys(e for final in comparison.final.values() if isinstance(final.get("engines"), dict)
                                 for e in final["engines"]))  # in the problem's order: PyBullet first
    if not engines:
        return []
    return [f"engine_{e}_{m}" for m, _ in CROSS_ENGINE_MEASURES for e in engines] \
        + [f"both_ways_{kind}" for _, kind in CROSS_ENGINE_RETENTIONS]


def _cross_value(final: dict[str, Any], key: str) -> float | None:
    """A cross-engine summary key's value in one run's ``final.json`` (None where it has none:
    a one-engine run beside cross-engine ones)."""
    if key.startswith("both_ways_"):
        field = {kind: f for f, kind in CROSS_ENGINE_RETENTIONS}[key.removeprefix("both_ways_")]
        value = final.get(field, {}).get("both_ways") if isinstance(final.get(field), dict) else None
    else:
        engines = final.get("engines")
        engine, _, measure = key.removeprefix("engine_").partition("_")
        value = engines.get(engine, {}).get(measure) if isinstance(engines, dict) else None
    return None if value is None else float(value)


def cross_engine_columns(comparison: Comparison) -> list[tuple[str, str]]:
    """(summary row key, column heading) of :func:`cross_engine_keys`, for the Markdown and HTML tables."""
    names, columns = dict(CROSS_ENGINE_MEASURES), []
    for key in cross_engine_keys(comparison):
        if key.startswith("engine_"):
            engine, _, measure = key.removeprefix("engine_").partition("_")
            columns.append((key, f"{names[measure]} in {engine}"))
        else:
            columns.append((key, f"retention both ways, {key.removeprefix('both_ways_')}"))
    return columns


CROSS_ENGINE_NOTE = ("runs trained across engines: their final trials and suite in each; retention both ways = "
                     "the lower engine's over the higher's, 1 = as good in each; median [IQR] over seeds")


def cross_engine_lines(comparison: Comparison, rows: Sequence[dict[str, Any]]) -> list[str]:
    """The table of a comparison's cross-engine runs, each measure in each engine and the
    retentions both ways (none: no lines)."""
    columns = cross_engine_columns(comparison)
    if not columns:
        return []
    lines = ["", f"Both engines ({CROSS_ENGINE_NOTE}):", "",
             "| optimizer | " + " | ".join(head for _, head in columns) + " |", "|---|" + "---|" * len(columns)]
    for r in rows:
        lines.append(f"| {cell_text(r['optimizer'])} | " + " | ".join(median_cell(r, k) for k, _ in columns) + " |")
    return lines


def format_number(x: float) -> str:
    """A report's number: 4 significant digits; ``-`` for NaN (no value)."""
    return "-" if x != x else f"{x:.4g}"


def _nulls(x: Any) -> Any:
    """NaN (no value: no runs, or no interval from one run) as JSON's null, which every JSON reader takes."""
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _nulls(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_nulls(v) for v in x]
    return x


def median_cell(row: dict[str, Any], key: str) -> str:
    """``median [q1, q3]`` of a summary row's ``key``."""
    median, q1, q3 = (format_number(row[f"{key}_{q}"]) for q in ("median", "q1", "q3"))
    return f"{median} [{q1}, {q3}]"


def interval_cell(value: float, low: float, high: float) -> str:
    """``value [low, high]``, a value and its confidence interval; the value alone when the
    interval is NaN (one run)."""
    if low != low:
        return format_number(value)
    return f"{format_number(value)} [{format_number(low)}, {format_number(high)}]"


def improvement_table(rows: Sequence[dict[str, Any]]) -> list[list[str]]:
    """The probability-of-improvement matrix as text cells: row X, column Y, P(X improves on Y)."""
    labels = [r["optimizer"] for r in rows]
    table = []
    for r in rows:
        cells = [r["optimizer"]]
        for other in labels:
            key = f"p_improvement_over_{other}"
            cells.append(interval_cell(r[key], r[f"{key}_low"], r[f"{key}_high"]) if key in r else "-")
        table.append(cells)
    return table


SEPARATION_NOTE = (
    "Each pair, the one whose runs more often end above first: P(higher's final fitness > lower's) [{ci}] "
    "and the two-sided permutation test of it (Mann-Whitney; the direction is read off the runs; exact up to "
    "9 runs against 9, else 50,000 random splits), with Holm's correction over the pairs; separated when the "
    "adjusted p <= {level:g}. With n and m runs p cannot go below 2 / C(n + m, n): 0.1 for 3 against 3, so 3 "
    "seeds a method never separate two methods by this test, however far apart; 5 against 5 can (0.0079), "
    "and over 3 pairs Holm asks the smallest for p <= 0.05 / 3.")
"""How the separation table is judged (summary.md and report.html): see :func:`separation_note`."""


def separation_note() -> str:
    return SEPARATION_NOTE.format(ci=f"{CONFIDENCE:.0%} CI", level=SIGNIFICANCE)


def separation_table(comparison: Comparison) -> list[list[str]]:
    """Whether the runs tell each pair of optimisers apart (:func:`.intervals.separations`), as
    text cells: higher, lower, P(higher > lower) [CI], p, p adjusted (Holm), separated."""
    table = []
    for f in separations(final_scores(comparison)):
        if f.separated:
            word = "yes"
        elif not f.reachable():
            word = f"no: {f.runs[0]} and {f.runs[1]} runs cannot (smallest p {smallest_p(*f.runs):.2g}"
            word += f", {f.family} pairs)" if f.family > 1 else ")"
        else:
            word = "no"
        p = f.p_improvement
        table.append([f.higher, f.lower, interval_cell(p.value, p.low, p.high), f"{f.p_value:.3g}",
                      f"{f.p_adjusted:.3g}", word])
    return table


def separation_lines(comparison: Comparison) -> list[str]:
    """:func:`separation_table` as Markdown, after the line that says how it is judged."""
    table = separation_table(comparison)
    if not table:
        return []
    return (["", f"Told apart? {separation_note()}", "", "| higher | lower | P(higher > lower) | p | p, Holm | separated |",
             "|---|---|---|---|---|---|"] + ["| " + " | ".join([*map(cell_text, cells[:2]), *cells[2:]]) + " |"
                                             for cells in table])


def stretches(sessions: Sequence[dict[str, Any]]) -> list[tuple[float, str]]:
    """``(from simulated second, kind of CPU)`` of each session that the run's result still
    stands on: a session that a later one restarted from at or before its own start (a kill
    before its first checkpoint, a checkpoint deleted) made nothing that was kept."""
    kept: list[tuple[float, str]] = []
    for s in sessions:
        start = float(s["from_sim_seconds"])
        while kept and kept[-1][0] >= start:
            kept.pop()
        kept.append((start, s["machine"].get("cpu_class", "?")))
    return kept


def machine_lines(comparison: Comparison) -> list[str]:
    """Where the finished runs were made, from each run's ``sessions.jsonl``: one line when
    every stretch of every run was made on one kind of CPU, else a line per run with the kind
    that went on from each simulated second (PPO's and CMA-ES's numbers depend on the kind)."""
    made: dict[str, list[tuple[float, str]] | str] = {}
    for run in comparison.runs:
        if run.status != "done":
            continue
        name = Path(run.run_dir).name
        try:
            made[name] = stretches(read_sessions(comparison.out_dir / name / SESSIONS_FILE)) or "not recorded"
        except ValueError:
            made[name] = f"unreadable {SESSIONS_FILE}"
    kinds = {kind for m in made.values() if not isinstance(m, str) for _, kind in m}
    if not made:
        return []
    if len(kinds) == 1 and all(not isinstance(m, str) for m in made.values()):
        return ["", f"Every run was made on one kind of CPU: {kinds.pop()} (each run's {SESSIONS_FILE})."]
    if all(m == "not recorded" for m in made.values()):
        return ["", f"Where the runs were made is not recorded: no run has a {SESSIONS_FILE} (runs started "
                "before the harness recorded sessions, on 2026-12-19, have none)."]
    lines = ["", f"Where the runs were made (each run's {SESSIONS_FILE}: the kind of CPU that went on from each "
             "simulated second; PPO's and CMA-ES's numbers depend on it):", "", "| run | made on |", "|---|---|"]
    for name, m in made.items():
        lines.append(f"| {cell_text(name)} | {cell_text(m if isinstance(m, str) else stretches_cell(m))} |")
    return lines


def divergences(comparison: Comparison) -> list[tuple[str, str, int, str]]:
    """Every place a finished run's trials diverged: (run, where, trials, first reason), where is
    ``training`` (its evaluations during the run, from the curve's ``diverged``), ``final`` (the
    problem's own trials), ``suite: CONDITION`` or ``transfer: ENGINE``."""
    found = []
    moved = transfers(comparison)
    for r in comparison.runs:
        name = r.run_dir.name
        final = comparison.final.get(name, {})
        curve = read_curve(r.run_dir) if r.status == "done" and exists(r.run_dir / "curve.jsonl") else []
        trained = sum(int(line.get("diverged", 0)) for line in curve)
        places = [("training", {"diverged": trained})] + [("final", final)] \
            + [(f"suite: {c}", v) for c, v in final.get("suite", {}).items()] \
            + [(f"transfer: {e}", t) for e, t in moved.get(name, {}).items()]
        found += [(name, where, int(d["diverged"]), str(d.get("divergence", ""))) for where, d in places
                  if isinstance(d, dict) and d.get("diverged")]
    return found


def diverged_lines(comparison: Comparison) -> list[str]:
    """The table of :func:`divergences` (none: no lines)."""
    found = divergences(comparison)
    if not found:
        return []
    return ["", f"Diverged trials (the physics blew up; each trial scored {DIVERGED_FITNESS:g}, never ranked as a "
            "gait; training counts evaluations, of K trials each on a varied problem):", "",
            "| run | where | trials | first reason |", "|---|---|---|---|"] + \
        [f"| {cell_text(n)} | {cell_text(w)} | {k} | {cell_text(why)} |" for n, w, k, why in found]


STRETCHES_SHOWN = 6
"""The most stretches a run's cell lists in the table of where runs were made; the rest are counted."""


def stretches_cell(made: Sequence[tuple[float, str]]) -> str:
    """A run's stretches as one cell: every one, or the first and last few and how many between."""
    parts = [f"{kind} from {start:,.0f} s" for start, kind in made]
    if len(parts) > STRETCHES_SHOWN:
        half = STRETCHES_SHOWN // 2
        parts = parts[:half] + [f"... {len(parts) - 2 * half:,} more ..."] + parts[-half:]
    return "; ".join(parts)


def cell_text(text: Any) -> str:
    """``text`` as one Markdown table cell: control characters escaped (:func:`.run_files.printable`), ``|`` too."""
    return printable(text).replace("|", "\\|")


def energy_heading(comparison: Comparison) -> str:
    """The energy column's heading, in the unit of the body the final evaluations ran on
    (:attr:`.Problem.energy_unit`: N·m·s for torque motors, J for the muscle body's metabolic
    cost). A comparison holds runs of one problem, so of one body."""
    for final in comparison.final.values():
        problem = final.get("protocol", {}).get("problem") if isinstance(final.get("protocol"), dict) else None
        if isinstance(problem, dict):
            return f"energy {Problem.from_dict(problem).energy_unit}"
    return "energy N·m·s"


def write_summary(comparison: Comparison) -> list[dict[str, Any]]:
    """Write summary.md, .csv and .json of ``comparison``; set ``comparison.summary`` to the
    Markdown table; return the rows."""
    rows = summary_rows(comparison)
    out = comparison.out_dir
    buf = io.StringIO()
    if rows:
        fields = list(dict.fromkeys(key for r in rows for key in r))  # a row has no P(improvement) over itself
        writer = csv.DictWriter(buf, fieldnames=fields, restval="")
        writer.writeheader()
        writer.writerows(rows)
    write_text(out / "summary.csv", buf.getvalue())
    ci = f"{CONFIDENCE:.0%} CI"
    lines = [f"| optimizer | runs (failed) | final fitness, median [IQR] | final fitness, IQM [{ci}] | distance m "
             f"| {energy_heading(comparison)} | budget used, sim s | wall s |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        cells = [median_cell(r, k) for k in COLUMNS]
        cells.insert(1, interval_cell(r["fitness_iqm"], r["fitness_iqm_low"], r["fitness_iqm_high"]))
        lines.append(f"| {cell_text(r['optimizer'])} | {r['runs']} ({r['failed']}) | " + " | ".join(cells)
                     + f" | {format_number(r['sim_seconds_median'])} | {format_number(r['wall_seconds_median'])} |")
    if len(rows) > 1:
        lines += ["", f"Probability of improvement, P(row's final fitness > column's) [{ci}], over pairs of runs "
                  "(ties count half):", "",
                  "| optimizer | " + " | ".join(cell_text(r["optimizer"]) for r in rows) + " |",
                  "|---|" + "---|" * len(rows)]
        lines += ["| " + " | ".join([cell_text(cells[0]), *cells[1:]]) + " |" for cells in improvement_table(rows)]
        lines += separation_lines(comparison)
    lines += ["", "Robustness suite (held-out worlds, one change each from the nominal one; fitness, median "
              "over seeds; robust = median over the conditions but nominal; retention = robust / nominal):", "",
              "| optimizer | " + " | ".join(CONDITIONS) + " | robust fitness [IQR] | retention [IQR] |",
              "|---|" + "---|" * (len(CONDITIONS) + 2)]
    for r in rows:
        cells = [format_number(r[f"suite_{n}_median"]) for n in CONDITIONS]
        cells += [median_cell(r, k) for k in ("robust_fitness", "retention")]
        lines.append(f"| {cell_text(r['optimizer'])} | " + " | ".join(cells) + " |")
    lines += cross_engine_lines(comparison, rows)
    for engine in transfer_engines(comparison):
        lines += ["", f"Transfer to {engine} (each best replayed there; kept = fitness there / fitness in the "
                  "engine it was trained in; median [IQR] over seeds):", "",
                  f"| optimizer | fitness in {engine} | kept |", "|---|---|---|"]
        for r in rows:
            cells = [median_cell(r, f"transfer_{engine}_{k}") for k in ("fitness", "kept")]
            lines.append(f"| {cell_text(r['optimizer'])} | " + " | ".join(cells) + " |")
    lines += diverged_lines(comparison)
    lines += machine_lines(comparison)
    comparison.summary = "\n".join(lines) + "\n"
    write_text(out / "summary.md", comparison.summary)
    write_text(out / "summary.json", json.dumps(_nulls(rows), indent=2, allow_nan=False) + "\n")
    return rows


def plot_profiles(comparison: Comparison, path: Path) -> None:
    """The performance profile of the final fitness: per optimiser, the fraction of its runs
    scoring above each threshold, with the 95 % bootstrap band (Agarwal et al. 2021)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scores = final_scores(comparison)
    taus = profile_thresholds(scores)
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=120)
    for label, (fraction, low, high) in sorted(performance_profiles(scores, taus).items()):
        line, = ax.plot(taus, fraction, label=f"{label} (n={len(scores[label])})", drawstyle="steps-post")
        if np.isfinite(low).all():
            ax.fill_between(taus, low, high, color=line.get_color(), alpha=0.15, linewidth=0, step="post")
    ax.set_xlabel("final fitness threshold tau")
    ax.set_ylabel("fraction of runs with final fitness > tau")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title("performance profile of the final fitness")
    _finish(fig, ax, any(len(v) for v in scores.values()), path)


def _best_so_far_on(grid: np.ndarray, curve: list[dict[str, Any]], key: str) -> np.ndarray:
    x = np.array([c["sim_seconds"] for c in curve])
    y = np.maximum.accumulate(np.array([c[key] for c in curve]))
    idx = np.searchsorted(x, grid, side="right") - 1
    inside = (idx >= 0) & (grid <= x[-1])  # a run draws no line before its first or after its last point
    return np.where(inside, y[np.clip(idx, 0, None)], np.nan)


def plot_curves(run_dirs: Sequence[Path], path: Path, key: str = "best", title: str = "", log_x: bool = False,
                marks: Sequence[float] = (), log_y: bool = False) -> None:
    """Fitness against simulated seconds: per optimiser, the median over its runs and the
    interquartile band. Runs are grouped by the ``label`` in their ``result.json``/``run.json``.
    ``log_x``: simulated seconds on a log axis, from the earliest point of any run (a sample-
    efficiency comparison's early budgets, where a GA's first generation and an RL agent's first
    evaluation lie, take a decade of their own); ``marks``: dotted vertical lines at these
    simulated seconds (the sample budgets of :func:`.sample_budgets.leaders_markdown`'s table);
    ``log_y``: fitness on a log axis (methods a decade apart stay readable; a zero is not drawn)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups: dict[str, list[list[dict[str, Any]]]] = defaultdict(list)
    for d in map(Path, run_dirs):
        curve = read_curve(d) if exists(d / "curve.jsonl") else []
        if curve:
            spec = read_run_spec(d)
            label = spec["optimizer"] + (f":{spec['preset']}" if spec.get("preset") else "")
            groups[label].append(curve)
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=120)
    end = max((c[-1]["sim_seconds"] for curves in groups.values() for c in curves), default=1.0)
    points = [c["sim_seconds"] for curves in groups.values() for curve in curves for c in curve]
    start = min((p for p in points if p > 0), default=min(1.0, end))
    even = np.geomspace(start, max(end, start), 300) if log_x else np.linspace(0, end, 300)
    grid = np.union1d(even, points)  # every run's own points, its last one included
    for label, curves in sorted(groups.items()):
        ys = np.array([_best_so_far_on(grid, c, key) for c in curves])
        with warnings.catch_warnings():  # before a run's first point its curve is NaN: "all-NaN slice"
            warnings.simplefilter("ignore", RuntimeWarning)
            q1, med, q3 = np.nanpercentile(ys, [25, 50, 75], axis=0)
        line, = ax.plot(grid, med, label=f"{label} (n={len(curves)})")
        ax.fill_between(grid, q1, q3, color=line.get_color(), alpha=0.2, linewidth=0)
    for s in marks:
        ax.axvline(s, color="0.5", linestyle=":", linewidth=0.8)
    if log_x:
        from matplotlib.ticker import FuncFormatter

        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:,.0f}"))
    if log_y:
        ax.set_yscale("log")
    ax.set_xlabel("simulated seconds of budget spent" + (" (log scale)" if log_x else ""))
    ax.set_ylabel(f"{key} fitness so far" + (" (log scale)" if log_y else ""))
    ax.set_title(title or "fitness over simulated time")
    _finish(fig, ax, bool(groups), path)


def _finish(fig: Any, ax: Any, legend: bool, path: Path) -> None:
    """Grid, legend (if any line), and the figure written as a PNG, atomically."""
    import matplotlib.pyplot as plt

    ax.grid(alpha=0.3)
    if legend:
        ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    write_bytes(Path(path), buf.getvalue())
