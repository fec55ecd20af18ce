"""The robust-paper-scale campaign's verdict on its three questions, stated before its runs
(``README.md``): ``verdict.md``, written from the runs' files; it runs nothing.

    python experiments/robust-paper-scale/verdict.py            # from the repository's root
    python experiments/robust-paper-scale/verdict.py --flat F --flat-mujoco M --robust R --cross C --out V.md

It reads three groups of runs, each judged on the same held-out worlds, the robustness suite's
(:mod:`optimizers.common.trials.robustness`), in both engines:

* **flat**: the committed paper-budget runs (``experiments/paper-budget``, the paper's problem,
  PyBullet): their ``final.json`` (the PyBullet suite) and, from copies of their files, the
  MuJoCo suite (``flat-mujoco/RUN/transfer.json``, ``humanoid-crawl transfer --suite-episodes``);
* **robust**: ``robust/`` (the robust problem, PyBullet): ``final.json`` and ``transfer.json``;
* **cross-engine**: ``cross-engine/`` (the cross-engine problem): ``final.json``, which holds
  both engines' suites (``engines``).

A row compares two groups on one measure by the fair-verdict rule (docs/fairness.md,
``examples/paper_claims.py``): the exact two-sided permutation test of P(A > B), Holm's
correction over the six rows (one family), a row **holds** when A's median is above B's and
its adjusted p <= 0.05, and is otherwise **not separated**, its effect reported as it is.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "examples"))
sys.path.insert(0, str(ROOT))

from optimizers.common.running.comparison import load_finished  # noqa: E402
from optimizers.common.trials.cross_engine_final import retention_both_ways  # noqa: E402
from optimizers.common.storage.results import write_text  # noqa: E402
from optimizers.common.storage.run_files import exists, read_transfer  # noqa: E402
from paper_claims import ALPHA, RULE_TEXT, TABLE_HEAD, between, finding_row, judge  # noqa: E402

HERE = Path(__file__).resolve().parent
FLAT = ROOT / "experiments" / "paper-budget"
FLAT_MUJOCO = HERE / "flat-mujoco"
ROBUST = HERE / "robust"
CROSS = HERE / "cross-engine"

THRESHOLD = 0.8
"""Question 3's retention both ways (the issue's): within 20 % in each engine of the other."""
MOONSHOT = 0.9
"""The issue's goal: a gait that keeps 0.9 of its nominal efficiency over the suite and across engines."""


@dataclass(frozen=True)
class Gait:
    """One run's best, measured on the suite in both engines."""

    run: str
    robust: dict[str, float]
    """The robust fitness (median over the suite's conditions but nominal) per engine."""
    nominal: dict[str, float]
    """The suite's nominal condition (the paper's exact trial) per engine."""
    trained: float
    """The robust fitness of the problem it was trained on: its engine's, or the engines' aggregate."""
    run_dir: Path | None = None
    """Its run folder (its ``best.json``)."""
    suites: dict[str, dict] = field(default_factory=dict)
    """The robustness suite per engine, as in ``final.json``: {condition: {fitness, distance, ...}}."""

    @property
    def both_ways(self) -> float:
        """Transfer retention both ways of the robust fitness (:func:`retention_both_ways`)."""
        return retention_both_ways(self.robust)["both_ways"]

    @property
    def nominal_both_ways(self) -> float:
        return retention_both_ways(self.nominal)["both_ways"]

    @property
    def survival(self) -> float:
        """The moonshot's measure: the lower engine's robust fitness / the PyBullet nominal fitness."""
        base = self.nominal["pybullet"]
        return min(self.robust.values()) / base if base > 0 else math.nan


def _one_engine(run_dir: Path, final: dict, transfer_dir: Path) -> Gait | None:
    """A one-engine run's gait, its MuJoCo suite from ``transfer_dir``'s ``transfer.json`` (None without one)."""
    if not exists(transfer_dir / "transfer.json"):
        return None
    mujoco = read_transfer(transfer_dir).get("mujoco", {})
    if "suite" not in mujoco or "fitness" not in mujoco["suite"].get("nominal", {}):
        return None
    return Gait(run_dir.name, {"pybullet": final["robust_fitness"], "mujoco": mujoco["robust_fitness"]},
                {"pybullet": final["suite"]["nominal"]["fitness"], "mujoco": mujoco["suite"]["nominal"]["fitness"]},
                final["robust_fitness"], run_dir, {"pybullet": final["suite"], "mujoco": mujoco["suite"]})


def _cross(run_dir: Path, final: dict) -> Gait | None:
    engines = final.get("engines")  # checked by type when read (run_files.read_final)
    if not isinstance(engines, dict) or set(engines) != {"pybullet", "mujoco"} \
            or any("fitness" not in e.get("suite", {}).get("nominal", {}) for e in engines.values()):
        return None
    return Gait(run_dir.name, {e: float(engines[e]["robust_fitness"]) for e in engines},
                {e: float(engines[e]["suite"]["nominal"]["fitness"]) for e in engines}, final["robust_fitness"],
                run_dir, {e: engines[e]["suite"] for e in engines})


def gaits(folder: Path, kind: str, labels: Sequence[str] | None,
          flat_mujoco: Path = FLAT_MUJOCO) -> tuple[dict[str, list[Gait]], list[str]]:
    """Each label's measured gaits in ``folder`` (``kind``: flat, robust or cross; a flat run's
    MuJoCo suite is in ``flat_mujoco``; ``labels`` None: every method there), and the runs left
    out (and why)."""
    out: dict[str, list[Gait]] = {label: [] for label in labels or ()}
    left: list[str] = []
    if not folder.is_dir():
        return out, [f"{folder} (not made yet)"]
    comparison, unfinished = load_finished(folder, evaluate_missing=False)
    left += [f"{folder.name}/{name} (unfinished)" for name in unfinished]
    for r in comparison.runs:
        if labels is None:
            out.setdefault(r.label, [])
        if r.label not in out:
            continue
        final = comparison.final.get(r.run_dir.name)
        if r.status != "done" or final is None:
            left.append(f"{folder.name}/{r.run_dir.name} ({'failed' if r.status != 'done' else 'no final evaluation'})")
            continue
        if kind == "cross":
            gait = _cross(r.run_dir, final)
        else:
            gait = _one_engine(r.run_dir, final, flat_mujoco / r.run_dir.name if kind == "flat" else r.run_dir)
        if gait is None:
            left.append(f"{folder.name}/{r.run_dir.name} (no suite in MuJoCo yet)")
        else:
            out[r.label].append(gait)
    return out, left


ROWS = (
    # question, claim, (group, label) A, (group, label) B, measure
    (1, ("robust", "ga:integral"), ("flat", "ga:integral"), "pybullet"),
    (1, ("robust", "cma"), ("flat", "cma"), "pybullet"),
    (2, ("robust", "ga:sensory"), ("robust", "ga:integral"), "pybullet"),
    (2, ("cross-engine", "ga:sensory"), ("cross-engine", "ga:integral"), "trained"),
    (3, ("cross-engine", "ga:integral"), ("flat", "ga:integral"), "both_ways"),
    (3, ("cross-engine", "ga:integral"), ("robust", "ga:integral"), "both_ways"),
)
"""The verdict's six rows, fixed before the runs (README, *The rule*): A > B on the measure."""
MEASURE_NAMES = {"pybullet": "robust fitness, PyBullet suite",
                 "trained": "robust fitness of the training problem (engines' mean)",
                 "both_ways": "transfer retention both ways (robust fitness)"}


def measure(g: Gait, key: str) -> float:
    if key == "pybullet":
        return g.robust["pybullet"]
    if key == "mujoco":
        return g.robust["mujoco"]
    if key == "trained":
        return g.trained
    return getattr(g, key)


def _median_range(values: Sequence[float]) -> str:
    values = [v for v in values if math.isfinite(v)]
    if not values:
        return "-"
    return f"{statistics.median(values):.4g} [{min(values):.4g}, {max(values):.4g}]"


def verdict_markdown(groups: dict[str, dict[str, list[Gait]]], left: Sequence[str]) -> str:
    rows = []
    for question, (ga, la), (gb, lb), key in ROWS:
        a = (f"{ga} {la}", [measure(g, key) for g in groups[ga][la]])
        b = (f"{gb} {lb}", [measure(g, key) for g in groups[gb][lb]])
        rows.append(between(f"Q{question}: {a[0]} > {b[0]}", MEASURE_NAMES[key], a, b, higher=True))
    found = judge(rows)
    lines = ["The three questions of `README.md`, stated before the runs, judged by the rule of docs/fairness.md "
             "(`examples/paper_claims.py`). Values: median [IQR] (n runs).", "", *TABLE_HEAD]
    lines += [finding_row(f) for f in found]
    lines += ["", RULE_TEXT.format(alpha=ALPHA, rows=sum(f.p_adjusted == f.p_adjusted for f in found), within="",
                                   every="")]
    lines += ["", f"**Question 3's threshold**: runs whose transfer retention both ways (robust fitness) is >= "
              f"{THRESHOLD:g}, of the group's runs; median [min, max]. A property of each gait, not a test.", "",
              "| group | runs >= 0.8 | retention both ways | PyBullet robust | MuJoCo robust | nominal both ways |",
              "|---|---|---|---|---|---|"]
    best: tuple[float, str] = (-math.inf, "none")
    for group, by_label in groups.items():
        for label, gs in by_label.items():
            if not gs:
                lines.append(f"| {group} {label} | no runs yet | - | - | - | - |")
                continue
            held = sum(g.both_ways >= THRESHOLD for g in gs)
            lines.append(f"| {group} {label} | {held} of {len(gs)} | {_median_range([g.both_ways for g in gs])} "
                         f"| {_median_range([g.robust['pybullet'] for g in gs])} "
                         f"| {_median_range([g.robust['mujoco'] for g in gs])} "
                         f"| {_median_range([g.nominal_both_ways for g in gs])} |")
            for g in gs:
                if math.isfinite(g.survival) and g.survival > best[0]:
                    best = (g.survival, f"{group}/{g.run}")
    lines += ["", f"**The moonshot** (a gait keeping >= {MOONSHOT:g} of its nominal PyBullet efficiency over the "
              f"suite in both engines: the lower engine's robust fitness / nominal): best "
              + (f"{best[1]}, {best[0]:.3f}" if best[1] != "none" else "not measured yet") + "."]
    lines += ["", "Runs left out: " + (", ".join(left) if left else "none") + "."]
    return "\n".join(lines) + "\n"


GROUPS = (("flat", "flat", ("ga:integral", "cma")),
          ("robust", "robust", ("ga:integral", "ga:sensory", "cma")),
          ("cross-engine", "cross", ("ga:integral", "ga:sensory")))
"""The campaign's groups: (name, kind, methods)."""


def campaign_gaits(flat: Path = FLAT, flat_mujoco: Path = FLAT_MUJOCO, robust: Path = ROBUST,
                   cross: Path = CROSS, every_method: bool = False) -> tuple[dict[str, dict[str, list[Gait]]], list[str]]:
    """Every measured gait of the campaign, {group: {method: gaits}}, and the runs left out (and
    why): of the methods of :data:`GROUPS`, or with ``every_method`` of whatever the folders hold."""
    groups, left = {}, []
    for (group, kind, labels), folder in zip(GROUPS, (flat, robust, cross)):
        groups[group], missing = gaits(folder, kind, None if every_method else labels, flat_mujoco)
        left += missing
    return groups, left


def add_folder_arguments(parser: argparse.ArgumentParser) -> None:
    """The campaign's folders as options (``--flat``, ``--flat-mujoco``, ``--robust``, ``--cross``),
    for :func:`campaign_gaits`."""
    parser.add_argument("--flat", type=Path, default=FLAT, help="the flat runs (default experiments/paper-budget)")
    parser.add_argument("--flat-mujoco", type=Path, default=FLAT_MUJOCO, help="their copies with the MuJoCo suite")
    parser.add_argument("--robust", type=Path, default=ROBUST)
    parser.add_argument("--cross", type=Path, default=CROSS)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_folder_arguments(parser)
    parser.add_argument("--out", type=Path, default=HERE / "verdict.md")
    args = parser.parse_args(argv)
    try:
        groups, left = campaign_gaits(args.flat, args.flat_mujoco, args.robust, args.cross)
    except ValueError as e:  # a malformed file: one line naming it
        parser.error(str(e))
    write_text(args.out, verdict_markdown(groups, left))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
