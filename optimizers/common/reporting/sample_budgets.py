"""Who leads at which sample budget: each method's best fitness so far at chosen simulated
seconds, over its runs, read from the run folders' ``curve.jsonl`` (issue 47, item 4).

The curve plot (:func:`.report.plot_curves`) draws the same medians and bands over the whole
budget; this table states them at a few budgets, with the leader (the highest median) at each.
A run's best so far at ``s`` simulated seconds is the highest ``key`` of its curve points logged
at or before ``s`` (the points are where the optimiser logged: a GA's generations, CMA-ES's,
an RL agent's evaluations of its deterministic policy, ``n_evaluations`` a run); before its
first point it has none (NaN, left out of the median, and the table's n says so), and after its
last it keeps its last best up to its own budget (a run stops a little short of its budget when
the next generation would not fit, which leaves its best unchanged).

What it is not: the best a run *given* ``s`` simulated seconds would reach. A method's schedule
spans its whole budget (SAC's learning rate decays to 0 over it, the GA anneals to it, CMA-ES's
step size adapts on), so the value at ``s`` is where a run of the full budget stood then.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..storage.run_files import exists, printable, read_curve, read_run_spec

SAMPLE_BUDGET_FRACTIONS = (0.125, 0.25, 0.5, 0.75, 1.0)
"""The default budgets of the table, as fractions of the runs' budget: an eighth (just past an
RL agent's first evaluation at its default ``n_evaluations`` = 10, which a curve logs after the
tenth of the budget and the evaluation's own charge), then the quarters to the end."""


def run_label(run_dir: Path) -> str:
    """The optimiser entry of a run folder (``ga:integral``), from its ``run.json``."""
    spec = read_run_spec(run_dir)
    return spec["optimizer"] + (f":{spec['preset']}" if spec.get("preset") else "")


def best_so_far_at(run_dir: Path, at: Sequence[float], key: str = "best") -> np.ndarray:
    """The run's highest ``key`` at or before each of ``at`` (simulated s): NaN before its first
    point, its last best from its last point up to its budget, NaN past its budget."""
    curve = read_curve(run_dir)
    if not curve:
        return np.full(len(at), np.nan)
    x = np.array([c["sim_seconds"] for c in curve], dtype=float)
    missing = [i + 1 for i, c in enumerate(curve) if key not in c]
    if missing:
        raise ValueError(f"{printable(run_dir / 'curve.jsonl')}: no {key!r} in point(s) {missing[:5]}; "
                         f"keys there: {', '.join(sorted(curve[0]))}")
    y = np.maximum.accumulate(np.array([c[key] for c in curve], dtype=float))
    budget = read_run_spec(run_dir).get("budget_sim_seconds") or x[-1]
    grid = np.asarray(at, dtype=float)
    idx = np.searchsorted(x, grid, side="right") - 1
    inside = (idx >= 0) & (grid <= max(budget, x[-1]))
    return np.where(inside, y[np.clip(idx, 0, None)], np.nan)


def default_budgets(run_dirs: Sequence[Path]) -> list[float]:
    """:data:`SAMPLE_BUDGET_FRACTIONS` of the largest budget among the runs (their ``run.json``)."""
    budgets = [read_run_spec(d).get("budget_sim_seconds") for d in run_dirs]
    largest = max((b for b in budgets if b), default=None)
    if largest is None:
        raise ValueError("no run names its budget (budget_sim_seconds in run.json); give the budgets with --at")
    return [largest * f for f in SAMPLE_BUDGET_FRACTIONS]


def best_at_budgets(run_dirs: Sequence[Path], at: Sequence[float], key: str = "best") -> dict[str, np.ndarray]:
    """By optimiser entry, an array (runs x ``at``) of each run's best so far at each budget;
    runs without a curve are left out."""
    if not at or any(not (math.isfinite(s) and s > 0) for s in at):
        raise ValueError(f"sample budgets must be one or more positive numbers of simulated seconds; got {list(at)}")
    groups: dict[str, list[np.ndarray]] = defaultdict(list)
    for d in map(Path, run_dirs):
        if exists(d / "curve.jsonl"):
            groups[run_label(d)].append(best_so_far_at(d, at, key))
    return {label: np.array(rows) for label, rows in sorted(groups.items())}


def _number(value: float) -> str:
    return "-" if not math.isfinite(value) else f"{value:.3g}"


def leaders_markdown(run_dirs: Sequence[Path], at: Sequence[float] | None = None, key: str = "best") -> str:
    """The table: a row per sample budget, a column per method with its median best so far
    [IQR] (n runs with a point by then), and the leader (highest median; ``tie`` when two share it)."""
    at = list(at) if at else default_budgets(run_dirs)
    values = best_at_budgets(run_dirs, at, key)
    if not values:
        raise ValueError("no run folder with a curve.jsonl among the runs given")
    labels = list(values)
    what = "Best fitness" if key == "best" else f"Highest `{key}`"
    lines = [f"{what} so far at each sample budget: median [IQR] over the runs (n runs with a "
             "point by then), from each run's curve.jsonl; the leader has the highest median. A value is where "
             "a run of the whole budget stood then, not what a run of that budget would reach.", "",
             "| simulated s | " + " | ".join(f"`{label}`" for label in labels) + " | leader |",
             "|---|" + "---|" * (len(labels) + 1)]
    for j, s in enumerate(at):
        cells, medians = [], {}
        for label in labels:
            column = values[label][:, j]
            column = column[np.isfinite(column)]
            if column.size:
                q1, med, q3 = np.percentile(column, [25, 50, 75])
                medians[label] = float(med)
                cells.append(f"{_number(med)} [{_number(q1)}, {_number(q3)}] ({column.size})")
            else:
                cells.append("- (0)")
        top = max(medians.values(), default=math.nan)
        leading = [label for label, m in medians.items() if m == top]
        leader = "-" if not leading else (f"`{leading[0]}`" if len(leading) == 1 else "tie: " + ", ".join(
            f"`{label}`" for label in leading))
        lines.append(f"| {s:,.0f} | " + " | ".join(cells) + f" | {leader} |")
    return "\n".join(lines) + "\n"
