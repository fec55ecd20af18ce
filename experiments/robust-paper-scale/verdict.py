"""The robust-paper-scale campaign's verdict on its three questions, stated before its runs
(``README.md``): ``verdict.md``, written from the runs' files; it runs nothing.

    python experiments/robust-paper-scale/verdict.py            # from the repository's root
    python experiments/robust-paper-scale/verdict.py --flat F --flat-mujoco M --robust R --cross C --out V.md

It reads three groups of runs, each judged on the same held-out worlds, the robustness suite's
(:mod:`optimizers.common.trials.robustness`), in both engines:

* **flat**: the paper-budget runs of the fairness rule's second edition
  (``experiments/paper-budget-v2``, the paper's problem, PyBullet, made by that campaign): their
  ``final.json`` (the PyBullet suite) and, from copies of their files, the MuJoCo suite
  (``flat-mujoco/RUN/transfer.json``, ``humanoid-crawl transfer --suite-episodes``);
* **robust**: ``robust/`` (the robust problem, PyBullet): ``final.json`` and, once each run is
  replayed there, ``transfer.json``;
* **cross-engine**: ``cross-engine/`` (the cross-engine problem): ``final.json``, which holds
  both engines' suites (``engines``).

A finished run counts in every row whose measure it has: a run whose MuJoCo suite is not made
yet is in the PyBullet rows and named (it waits for the rows of both engines); a run that did
not finish, or a seed of :data:`SEEDS` whose folder is not there yet, is left out and named.

A row compares two groups on one measure by the fair-verdict rule (docs/fairness.md,
``examples/paper_claims.py``): the exact two-sided permutation test of P(A > B), Holm's
correction over the six rows (one family), a row **holds** when A's median is above B's and
its adjusted p <= 0.05, and is otherwise **not separated**, its effect reported as it is.

**The floor** (:data:`FLOOR_FRACTION`): a retention is a ratio, and a gait that gets nowhere in
either engine keeps about all of its nothing. A gait *walks* when its robust fitness in each
engine is at least a quarter of the flat ``ga:integral`` runs' median nominal PyBullet fitness;
question 3 and the moonshot count only gaits that walk (README, *The rule*).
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
from optimizers.common.running.fairness import VERDICT_SEEDS  # noqa: E402
from optimizers.common.trials.cross_engine_final import retention_both_ways  # noqa: E402
from optimizers.common.storage.results import write_text  # noqa: E402
from optimizers.common.storage.run_files import exists, read_transfer  # noqa: E402
from paper_claims import ALPHA, RULE_TEXT, TABLE_HEAD, between, finding_row, judge  # noqa: E402

HERE = Path(__file__).resolve().parent
FLAT = ROOT / "experiments" / "paper-budget-v2"
FLAT_MUJOCO = HERE / "flat-mujoco"
ROBUST = HERE / "robust"
CROSS = HERE / "cross-engine"

ENGINES = ("pybullet", "mujoco")
SEEDS = tuple(range(VERDICT_SEEDS))
"""Every group's seeds, 0 to 4: the fair-verdict rule's five a method (docs/fairness.md)."""
THRESHOLD = 0.8
"""Question 3's retention both ways (the issue's): within 20 % in each engine of the other."""
MOONSHOT = 0.9
"""The issue's goal: a gait that keeps 0.9 of its nominal efficiency over the suite and across engines."""
FLOOR_FRACTION = 0.25
"""The floor, as a fraction of the flat ``ga:integral`` runs' median nominal PyBullet fitness (the
paper's GA on the paper's trial, at the paper's budget): a gait *walks* when its robust fitness
in each engine is at least this much of it. At the floor a gait covers, for the same energy, a
quarter of the flat GA's distance (6.7 to 10.4 m in 20 s in ``experiments/paper-budget``): it crawls.
Not higher, because the floor is to keep out gaits that do not walk, not to judge how well they
walk (question 1 does that), and varied worlds cost even good gaits efficiency (the flat GA's
``quick`` bests kept 0.64 of it over the suite, ``experiments/quick-paper``); not lower, because
below it a retention is a ratio of two small numbers (``experiments/quick-robust``'s ``ga:sensory``
seed 1 went 0.35 m on the nominal trial and scored 5.3 times its nominal fitness over the suite)."""
FLOOR_METHOD = "ga:integral"
"""The flat method whose median nominal fitness sets the floor."""


@dataclass(frozen=True)
class Gait:
    """One run's best, measured on the suite: in PyBullet always, in MuJoCo once its suite is made."""

    run: str
    robust: dict[str, float]
    """The robust fitness (median over the suite's conditions but nominal) per engine measured."""
    nominal: dict[str, float]
    """The suite's nominal condition (the paper's exact trial) per engine measured."""
    trained: float
    """The robust fitness of the problem it was trained on: its engine's, or the engines' aggregate."""
    run_dir: Path | None = None
    """Its run folder (its ``best.json``)."""
    suites: dict[str, dict] = field(default_factory=dict)
    """The robustness suite per engine, as in ``final.json``: {condition: {fitness, distance, ...}}."""

    @property
    def in_both(self) -> bool:
        """Whether its suite is measured in both engines."""
        return all(e in self.robust for e in ENGINES)

    @property
    def lower(self) -> float:
        """The lower engine's robust fitness (NaN until both are measured)."""
        return min(self.robust[e] for e in ENGINES) if self.in_both else math.nan

    @property
    def both_ways(self) -> float:
        """Transfer retention both ways of the robust fitness (:func:`retention_both_ways`; NaN
        until both engines are measured)."""
        return retention_both_ways(self.robust)["both_ways"] if self.in_both else math.nan

    @property
    def nominal_both_ways(self) -> float:
        return retention_both_ways(self.nominal)["both_ways"] if self.in_both else math.nan

    @property
    def survival(self) -> float:
        """The moonshot's measure: the lower engine's robust fitness / the PyBullet nominal fitness
        (NaN unless both engines are measured and the nominal fitness is above 0)."""
        base = self.nominal.get("pybullet", math.nan)
        return self.lower / base if base > 0 else math.nan

    def walks(self, floor: float) -> bool:
        """Whether its robust fitness in each engine is at least ``floor`` (False while either is
        unmeasured or the floor unknown)."""
        return self.in_both and math.isfinite(floor) and self.lower >= floor

    def retention_above(self, floor: float) -> float:
        """Question 3's measure: its retention both ways if it walks (:meth:`walks`), else 0 (it
        kept nothing worth keeping); NaN while either engine or the floor is unmeasured."""
        if not (self.in_both and math.isfinite(floor)):
            return math.nan
        return self.both_ways if self.walks(floor) else 0.0


@dataclass(frozen=True)
class Left:
    """A run not in every row, and why."""

    text: str
    """``folder/run (why)``."""
    every_row: bool = True
    """False: it is in the rows whose measure it has (a one-engine run awaiting its MuJoCo suite)."""


def _one_engine(run_dir: Path, final: dict, transfer_dir: Path) -> Gait | None:
    """A one-engine run's gait: PyBullet from ``final``, MuJoCo from ``transfer_dir``'s
    ``transfer.json`` once it holds the suite (None when ``final`` has no suite)."""
    if "fitness" not in final.get("suite", {}).get("nominal", {}):
        return None
    robust, nominal = {"pybullet": final["robust_fitness"]}, {"pybullet": final["suite"]["nominal"]["fitness"]}
    suites = {"pybullet": final["suite"]}
    mujoco = read_transfer(transfer_dir).get("mujoco", {}) if exists(transfer_dir / "transfer.json") else {}
    if "fitness" in mujoco.get("suite", {}).get("nominal", {}):
        robust["mujoco"], nominal["mujoco"] = mujoco["robust_fitness"], mujoco["suite"]["nominal"]["fitness"]
        suites["mujoco"] = mujoco["suite"]
    return Gait(run_dir.name, robust, nominal, final["robust_fitness"], run_dir, suites)


def _cross(run_dir: Path, final: dict) -> Gait | None:
    engines = final.get("engines")  # checked by type when read (run_files.read_final)
    if not isinstance(engines, dict) or set(engines) != set(ENGINES) \
            or any("fitness" not in e.get("suite", {}).get("nominal", {}) for e in engines.values()):
        return None
    return Gait(run_dir.name, {e: float(engines[e]["robust_fitness"]) for e in engines},
                {e: float(engines[e]["suite"]["nominal"]["fitness"]) for e in engines}, final["robust_fitness"],
                run_dir, {e: engines[e]["suite"] for e in engines})


def run_name(label: str, seed: int) -> str:
    """A run's folder name in a comparison folder (``compare``'s: ``ga-integral-seed0``)."""
    return f"{label.replace(':', '-')}-seed{seed}"


def gaits(folder: Path, kind: str, labels: Sequence[str] | None,
          flat_mujoco: Path = FLAT_MUJOCO) -> tuple[dict[str, list[Gait]], list[Left]]:
    """Each label's finished gaits in ``folder`` (``kind``: flat, robust or cross; a flat run's
    MuJoCo suite is in ``flat_mujoco``; ``labels`` None: every method there), and the runs left
    out of a row (and why), each seed of :data:`SEEDS` of ``labels`` not there yet among them."""
    out: dict[str, list[Gait]] = {label: [] for label in labels or ()}
    if not folder.is_dir():
        return out, [Left(f"{folder.name}/ (not made yet: its runs of "
                              f"{', '.join(labels or ('every method',))}, seeds {SEEDS[0]} to {SEEDS[-1]})")]
    left: list[Left] = []
    comparison, unfinished = load_finished(folder, evaluate_missing=False) if any(folder.glob("*/run.json")) \
        else (None, [])
    seen = set(unfinished)
    prefixes = None if labels is None else {label.replace(":", "-") for label in labels}
    left += [Left(f"{folder.name}/{name} (unfinished)") for name in unfinished
             if prefixes is None or name.rsplit("-seed", 1)[0] in prefixes]
    for r in comparison.runs if comparison else ():
        if labels is None:
            out.setdefault(r.label, [])
        seen.add(r.run_dir.name)
        if r.label not in out:
            continue
        final = comparison.final.get(r.run_dir.name)
        if r.status != "done" or final is None:
            left.append(Left(f"{folder.name}/{r.run_dir.name} "
                             f"({'failed' if r.status != 'done' else 'no final evaluation'})"))
            continue
        if kind == "cross":
            gait = _cross(r.run_dir, final)
        else:
            gait = _one_engine(r.run_dir, final, flat_mujoco / r.run_dir.name if kind == "flat" else r.run_dir)
        if gait is None:
            left.append(Left(f"{folder.name}/{r.run_dir.name} (no robustness suite"
                             + (" of both engines" if kind == "cross" else "") + " in its final.json)"))
            continue
        out[r.label].append(gait)
        if not gait.in_both:
            left.append(Left(f"{folder.name}/{r.run_dir.name} (no MuJoCo suite yet: in the PyBullet rows only)",
                             every_row=False))
    for label in labels or ():
        left += [Left(f"{folder.name}/{run_name(label, s)} (not there yet)") for s in SEEDS
                 if run_name(label, s) not in seen]
    return out, left


ROWS = (
    # question, (group, label) A, (group, label) B, measure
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
                 "both_ways": "transfer retention both ways (robust fitness; 0 below the floor)"}


def measure(g: Gait, key: str, floor: float = math.nan) -> float:
    """A row's measure of ``g`` (NaN where it is not measured yet: the row leaves it out)."""
    if key in ENGINES:
        return g.robust.get(key, math.nan)
    if key == "trained":
        return g.trained
    if key == "both_ways":
        return g.retention_above(floor)
    return getattr(g, key)


def floor_of(groups: dict[str, dict[str, list[Gait]]]) -> tuple[float, int]:
    """The floor (:data:`FLOOR_FRACTION` of the flat :data:`FLOOR_METHOD` runs' median nominal
    PyBullet fitness) and how many runs it is the median of; NaN with none."""
    base = [g.nominal["pybullet"] for g in groups.get("flat", {}).get(FLOOR_METHOD, [])]
    return (FLOOR_FRACTION * statistics.median(base), len(base)) if base else (math.nan, 0)


def moonshot_gait(groups: dict[str, dict[str, list[Gait]]], floor: float) -> tuple[str, str, Gait] | None:
    """(group, method, gait): the moonshot's gait, which the survivor page draws too. Among the
    gaits measured in both engines, those that walk (:meth:`Gait.walks`) first, and of them the
    highest moonshot measure (:attr:`Gait.survival`; one whose nominal fitness is not above 0 has
    none and comes after those that have), ties to the higher lower engine's robust fitness; if
    none walks, the highest lower engine's robust fitness (the nearest to the floor). Ties keep
    the first in the groups' order (flat, robust, cross-engine; methods as listed; seeds
    ascending). None without a gait measured in both engines."""
    def key(g: Gait) -> tuple[float, ...]:
        if g.walks(floor):
            return (1.0, g.survival if math.isfinite(g.survival) else -math.inf, g.lower)
        return (0.0, g.lower)

    best: tuple[str, str, Gait] | None = None
    for group, methods in groups.items():
        for method, found in methods.items():
            for g in found:
                if g.in_both and math.isfinite(g.lower) and (best is None or key(g) > key(best[2])):
                    best = (group, method, g)
    return best


def moonshot_text(found: tuple[str, str, Gait] | None, floor: float, floor_runs: int) -> str:
    """The moonshot's sentence: its gait, its measure, whether it walks and meets 0.9, how far."""
    head = (f"**The moonshot** (a gait that walks in both engines, its robust fitness in each at least the floor, "
            f"and keeps >= {MOONSHOT:g} of its nominal PyBullet efficiency over the suite in both: the lower "
            f"engine's robust fitness / its nominal; over every gait of the campaign's three folders measured in "
            f"both engines): ")
    if not math.isfinite(floor):
        return head + "not judged yet (no flat `ga:integral` run to set the floor)."
    if found is None:
        return head + "not measured yet (no gait has both engines' suites)."
    group, method, g = found
    name = f"{group} `{method}` {g.run}"
    if g.walks(floor):
        met = "met" if g.survival >= MOONSHOT else f"not met: {MOONSHOT - g.survival:.3f} short of {MOONSHOT:g}"
        return head + (f"{name}, {g.survival:.3f} (lower engine's robust fitness {g.lower:.4g}, nominal "
                       f"{g.nominal['pybullet']:.4g}): {met}.")
    return head + (f"not met: no gait walks in both engines; the nearest, {name}, reaches {g.lower:.4g} in its "
                   f"lower engine, {g.lower / floor:.2f} of the floor {floor:.4g}.")


def _median_range(values: Sequence[float]) -> str:
    values = [v for v in values if math.isfinite(v)]
    if not values:
        return "-"
    return f"{statistics.median(values):.4g} [{min(values):.4g}, {max(values):.4g}]"


def q3_answer(gs: Sequence[Gait], floor: float) -> str:
    """Question 3's answer for one cross-engine method: yes when all of its :data:`SEEDS` runs walk
    and keep >= :data:`THRESHOLD` both ways, partly when some do, no when none does."""
    measured = [g for g in gs if g.in_both]
    if not math.isfinite(floor) or not measured:
        return "not yet"
    held = sum(g.retention_above(floor) >= THRESHOLD for g in measured)
    answer = "yes" if held == len(SEEDS) else "partly" if held else "no"
    return answer + ("" if len(measured) == len(SEEDS) else f" so far ({len(measured)} of {len(SEEDS)} runs measured)")


def verdict_markdown(groups: dict[str, dict[str, list[Gait]]], left: Sequence[Left],
                     every: dict[str, dict[str, list[Gait]]] | None = None) -> str:
    """``verdict.md``: the six rows, question 3's threshold, the moonshot (over ``every``, the
    campaign's folders' gaits of any method; default ``groups``), the runs left out."""
    floor, floor_runs = floor_of(groups)
    rows = []
    for question, (ga, la), (gb, lb), key in ROWS:
        a = (f"{ga} {la}", [measure(g, key, floor) for g in groups[ga][la]])
        b = (f"{gb} {lb}", [measure(g, key, floor) for g in groups[gb][lb]])
        rows.append(between(f"Q{question}: {a[0]} > {b[0]}", MEASURE_NAMES[key], a, b, higher=True))
    found = judge(rows)
    lines = ["The three questions of `README.md`, stated before the runs, judged by the rule of docs/fairness.md "
             "(`examples/paper_claims.py`). Values: median [IQR] (n runs).", "", *TABLE_HEAD]
    lines += [finding_row(f) for f in found]
    lines += ["", RULE_TEXT.format(alpha=ALPHA, rows=sum(f.p_adjusted == f.p_adjusted for f in found), within="",
                                   every="")]
    floor_line = (f"{floor:.4g} ({FLOOR_FRACTION:g} x the median nominal PyBullet fitness of the flat `{FLOOR_METHOD}` "
                  f"runs, {floor_runs} of {len(SEEDS)})") if math.isfinite(floor) else \
        f"not known yet (no flat `{FLOOR_METHOD}` run)"
    lines += ["", f"**The floor**: {floor_line}. A gait walks when its robust fitness in each engine is at least the "
              "floor; question 3's retention of a gait that does not is 0.",
              "", f"**Question 3's threshold**: runs that walk and keep >= {THRESHOLD:g} both ways (robust fitness), "
              "of the group's runs measured in both engines; median [min, max]. A property of each gait, not a test.",
              "", "| group | runs that walk | runs that walk and keep >= 0.8 both ways | retention both ways (0 below the floor) "
              "| PyBullet robust | MuJoCo robust | nominal both ways |", "|---|---|---|---|---|---|---|"]
    for group, by_label in groups.items():
        for label, gs in by_label.items():
            both = [g for g in gs if g.in_both]
            if not both:
                lines.append(f"| {group} {label} | no runs in both engines yet | - | - | - | - | - |")
                continue
            walking = sum(g.walks(floor) for g in both)
            held = sum(g.retention_above(floor) >= THRESHOLD for g in both)
            lines.append(f"| {group} {label} | {walking} of {len(both)} | {held} of {len(both)} "
                         f"| {_median_range([g.retention_above(floor) for g in both])} "
                         f"| {_median_range([g.robust['pybullet'] for g in both])} "
                         f"| {_median_range([g.robust['mujoco'] for g in both])} "
                         f"| {_median_range([g.nominal_both_ways for g in both])} |")
    lines += ["", "Question 3, does cross-engine training keep >= 0.8 both ways (yes: all its runs; partly: some; "
              "no: none): " + "; ".join(f"`{label}` {q3_answer(gs, floor)}"
                                        for label, gs in groups["cross-engine"].items()) + "."]
    lines += ["", moonshot_text(moonshot_gait(every if every is not None else groups, floor), floor, floor_runs)]
    lines += ["", "Runs left out of every row: " + (", ".join(x.text for x in left if x.every_row) or "none") + ".",
              "", "Runs in the PyBullet rows only: " + (", ".join(x.text for x in left if not x.every_row) or "none")
              + "."]
    return "\n".join(lines) + "\n"


GROUPS = (("flat", "flat", ("ga:integral", "cma")),
          ("robust", "robust", ("ga:integral", "ga:sensory", "cma")),
          ("cross-engine", "cross", ("ga:integral", "ga:sensory")))
"""The campaign's groups: (name, kind, methods)."""


def campaign_gaits(flat: Path = FLAT, flat_mujoco: Path = FLAT_MUJOCO, robust: Path = ROBUST,
                   cross: Path = CROSS, every_method: bool = False) -> tuple[dict[str, dict[str, list[Gait]]], list[Left]]:
    """Every finished gait of the campaign, {group: {method: gaits}}, and the runs left out of a
    row (and why): of the methods of :data:`GROUPS`, or with ``every_method`` of whatever the
    folders hold (the moonshot's and the survivor's candidates)."""
    groups, left = {}, []
    for (group, kind, labels), folder in zip(GROUPS, (flat, robust, cross)):
        groups[group], missing = gaits(folder, kind, None if every_method else labels, flat_mujoco)
        left += missing
    return groups, left


def add_folder_arguments(parser: argparse.ArgumentParser) -> None:
    """The campaign's folders as options (``--flat``, ``--flat-mujoco``, ``--robust``, ``--cross``),
    for :func:`campaign_gaits`."""
    parser.add_argument("--flat", type=Path, default=FLAT, help="the flat runs (default experiments/paper-budget-v2)")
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
        every, _ = campaign_gaits(args.flat, args.flat_mujoco, args.robust, args.cross, every_method=True)
    except ValueError as e:  # a malformed file: one line naming it
        parser.error(str(e))
    write_text(args.out, verdict_markdown(groups, left, every))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
