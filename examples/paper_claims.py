"""The paper's claims about its two figures, each measured on ``paper_figures.py``'s runs and
judged by a stated rule: ``claims.md``.

    python examples/paper_claims.py experiments/paper-figures-small              # runs-small
    python examples/paper_claims.py experiments/paper-figures --scale paper      # runs-paper

``paper_figures.py`` writes the same file after its runs; this script reads the finished run
folders of both figures and runs nothing (a finished run without a ``final.json`` gets its final
evaluation, as ``humanoid-crawl summary`` gives it).

The claims (Rosen 2008, §3 and §4), and what measures each here:

1. Fig. 4, "the evolution was clearly working, as shown by the increasing fitness": the best
   distance, and the population's mean distance, of each ``ga:distance`` run at its last
   generation against its first.
2. Fig. 7, red against orange, annealing "seemed to prevent the fitness function from sliding
   backwards as much": the backsliding of the population mean (below) of ``ga:efficiency``
   against ``ga:annealed``; and §4, annealing "greatly improved the learning rate": the final
   population mean.
3. Fig. 7, green, integral frequencies reached "an end result that was about twice as efficient
   as before": ``ga:integral`` against ``ga:annealed``, the variant it adds to (``ga:integral`` is
   annealed too), by the final population mean (Fig. 7's quantity) and by the harness's final
   evaluation of each run's best.
4. Fig. 7, purple and light blue, symmetry and antisymmetry "resulted in slightly worse
   solutions" (§4): ``ga:symmetric`` and ``ga:antisymmetric`` against ``ga:integral``, which they
   add to, by the same two measures.

The paper defines none of these measures or rules; they are chosen here:

* **Backsliding** of a curve: the sum of its falls from one generation to the next, as a
  fraction of its highest value (0: it never falls; 0.5: its falls add up to half its peak).
* **Between variants** (claims 2 to 4): each variant's runs give a median [interquartile range];
  the ratio is of medians; P(A > B) is the probability of improvement over pairs of runs with its
  95 % bootstrap interval, as in ``summary.md`` (:mod:`optimizers.common.intervals`); p is the
  exact one-sided Mann-Whitney test of the claimed direction. The claim **holds** when the
  medians lie the claimed way and p <= ``ALPHA``; it **leans** when the medians lie the claimed
  way and p > ``ALPHA``; otherwise it **does not hold**. With 3 runs a variant, p <= 0.05 needs
  every run of one to beat every run of the other (p = 1/20).
* **Within runs** (claim 1): the claim holds when the measure rises in every run; p is the
  one-sided sign test (3 rising runs of 3: p = 1/8).
* **Size words**: "about twice" means a ratio in ``ABOUT_TWICE``; "slightly worse" a ratio in
  ``SLIGHTLY_LOWER``. A claim whose direction holds and whose ratio lies outside says so.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from optimizers import Comparison, load_curve
from optimizers.common.comparison import load_finished
from optimizers.common.intervals import CONFIDENCE, Interval, improvement_intervals
from optimizers.common.report import final_scores
from optimizers.common.results import write_text

ALPHA = 0.05
"""Largest one-sided p at which a claim between variants holds."""
ABOUT_TWICE = (1.5, 2.5)
"""The ratios that are "about twice" (claim 3): from 1.5 up to, not including, 2.5."""
SLIGHTLY_LOWER = (0.8, 1.0)
"""The ratios that are "slightly worse" (claim 4): lower, by less than a fifth."""


def backsliding(values: Sequence[float]) -> float:
    """The sum of a curve's falls from one point to the next, as a fraction of its highest value."""
    y = np.asarray(values, dtype=float)
    peak = float(np.max(y)) if len(y) else math.nan
    if len(y) < 2 or not peak > 0:
        return math.nan
    return float(np.clip(y[:-1] - y[1:], 0, None).sum() / peak)


@dataclass(frozen=True)
class Finding:
    """One claim measured: A against B, the claimed direction, the statistics and the verdict."""

    claim: str
    measure: str
    a: str
    b: str
    a_values: list[float]
    b_values: list[float]
    ratio: float
    p_improvement: Interval | None
    p_value: float
    verdict: str


def _median_iqr(values: Sequence[float]) -> str:
    if not values:
        return "no runs"
    q1, med, q3 = np.percentile(values, [25, 50, 75])
    return f"{med:.4g} [{q1:.4g}, {q3:.4g}]"


def _size(ratio: float, size: tuple[float, float] | None, words: str) -> str:
    if size is None:
        return ""
    inside = size[0] <= ratio < size[1]
    return f", {words}" if inside else f", but not {words} (ratio {ratio:.2f}; {words}: {size[0]:g} to {size[1]:g})"


def between(claim: str, measure: str, a: tuple[str, list[float]], b: tuple[str, list[float]], higher: bool,
            size: tuple[float, float] | None = None, size_words: str = "") -> Finding:
    """Claim: A's values are higher than B's (``higher``) or lower; judged as the module says."""
    from scipy import stats

    (a_label, x), (b_label, y) = a, b
    x = [v for v in x if math.isfinite(v)]
    y = [v for v in y if math.isfinite(v)]
    if len(x) < 2 or len(y) < 2:
        return Finding(claim, measure, a_label, b_label, x, y, math.nan, None, math.nan,
                       f"not judged: {len(x)} and {len(y)} finished runs (2 each needed)")
    ratio = float(np.median(x) / np.median(y)) if np.median(y) != 0 else math.nan
    p_improvement = improvement_intervals({a_label: x, b_label: y})[a_label, b_label]
    p_value = float(stats.mannwhitneyu(x, y, alternative="greater" if higher else "less", method="exact").pvalue)
    claimed_way = np.median(x) > np.median(y) if higher else np.median(x) < np.median(y)
    if not claimed_way:
        verdict = "does not hold"
    elif p_value <= ALPHA:
        verdict = "holds" + _size(ratio, size, size_words)
    else:
        verdict = f"leans (p > {ALPHA:g})" + _size(ratio, size, size_words)
    return Finding(claim, measure, a_label, b_label, x, y, ratio, p_improvement, p_value, verdict)


def within(claim: str, measure: str, label: str, pairs: list[tuple[float, float]]) -> Finding:
    """Claim: in each run the measure is higher at the last generation than at the first."""
    from scipy import stats

    first, last = [p[0] for p in pairs], [p[1] for p in pairs]
    if not pairs:
        return Finding(claim, measure, f"{label}, last generation", "first", [], [], math.nan, None, math.nan,
                       "not judged: no finished runs")
    rising = sum(b > a for a, b in pairs)
    p_value = float(stats.binomtest(rising, len(pairs), 0.5, alternative="greater").pvalue)
    verdict = (f"holds: rises in every run ({rising} of {len(pairs)})" if rising == len(pairs)
               else f"does not hold: rises in {rising} of {len(pairs)} runs")
    ratio = float(np.median(last) / np.median(first)) if np.median(first) != 0 else math.nan
    return Finding(claim, measure, f"{label}, last generation", "first generation", last, first, ratio, None,
                   p_value, verdict)


def _curves(comparison: Comparison, label: str) -> list[list[dict[str, Any]]]:
    return [load_curve(r.run_dir) for r in comparison.runs
            if r.label == label and r.status == "done" and (r.run_dir / "curve.jsonl").exists()]


def _per_run(comparison: Comparison, label: str, of: Callable[[list[dict[str, Any]]], float]
             ) -> tuple[str, list[float]]:
    return label, [of(c) for c in _curves(comparison, label) if c]


def _final_mean(curve: list[dict[str, Any]]) -> float:
    return float(curve[-1]["population_mean"])


def _backsliding(curve: list[dict[str, Any]]) -> float:
    return backsliding([line["population_mean"] for line in curve])


def findings(fig4: Comparison, fig7: Comparison) -> list[Finding]:
    """Every claim of the module docstring, measured on the two figures' comparisons."""
    best = final_scores(fig7)

    def final(label: str) -> tuple[str, list[float]]:
        return label, best.get(label, [])

    out = []
    for key, name in (("best", "best distance"), ("population_mean", "population mean distance")):
        pairs = [(float(c[0][key]), float(c[-1][key])) for c in _curves(fig4, "ga:distance") if c]
        out.append(within("Fig. 4: the fitness increases", f"{name}, m", "ga:distance", pairs))
    out.append(between("Fig. 7: annealing slides backwards less", "backsliding of the population mean",
                       _per_run(fig7, "ga:efficiency", _backsliding), _per_run(fig7, "ga:annealed", _backsliding),
                       higher=True))
    out.append(between("§4: annealing improves the learning rate", "final population mean",
                       _per_run(fig7, "ga:annealed", _final_mean), _per_run(fig7, "ga:efficiency", _final_mean),
                       higher=True))
    for measure, of in (("final population mean", lambda label: _per_run(fig7, label, _final_mean)),
                        ("final evaluation of the best", final)):
        out.append(between("Fig. 7: integral frequencies about twice as efficient", measure, of("ga:integral"),
                           of("ga:annealed"), higher=True, size=ABOUT_TWICE, size_words="about twice"))
    for preset in ("symmetric", "antisymmetric"):
        for measure, of in (("final population mean", lambda label: _per_run(fig7, label, _final_mean)),
                            ("final evaluation of the best", final)):
            out.append(between(f"§4: {preset} slightly worse", measure, of(f"ga:{preset}"), of("ga:integral"),
                               higher=False, size=SLIGHTLY_LOWER, size_words="slightly worse"))
    return out


def _p_cell(p: Interval | None) -> str:
    return "-" if p is None else f"{p.value:.2f} [{p.low:.2f}, {p.high:.2f}]"


def claims_markdown(found: Sequence[Finding], scale_name: str) -> str:
    """``claims.md``: a row per finding, then the rules it was judged by."""
    ci = f"{CONFIDENCE:.0%} CI"
    lines = [f"The paper's claims measured on this folder's runs ({scale_name} scale); rules in "
             "`examples/paper_claims.py`. Values: median [IQR] over runs.", "",
             f"| claim | measure | A | B | A / B | P(A > B) [{ci}] | p | verdict |", "|---|---|---|---|---|---|---|---|"]
    for f in found:
        lines.append(f"| {f.claim} | {f.measure} | {f.a}: {_median_iqr(f.a_values)} | {f.b}: {_median_iqr(f.b_values)} "
                     f"| {f.ratio:.2f} | {_p_cell(f.p_improvement)} | {f.p_value:.3g} | {f.verdict} |")
    lines += ["", f"Between variants a claim holds when the medians lie the claimed way and the exact one-sided "
                  f"Mann-Whitney p <= {ALPHA:g}, leans when they lie that way with a larger p; within runs (Fig. 4) "
                  "it holds when the measure rises in every run (p: one-sided sign test). \"About twice\": "
                  f"{ABOUT_TWICE[0]:g} to {ABOUT_TWICE[1]:g}; \"slightly worse\": {SLIGHTLY_LOWER[0]:g} to "
                  f"{SLIGHTLY_LOWER[1]:g}. Backsliding: the sum of the population mean's falls from one "
                  "generation to the next, over its peak."]
    return "\n".join(lines) + "\n"


def write_claims(fig4: Comparison, fig7: Comparison, path: Path, scale_name: str) -> list[Finding]:
    found = findings(fig4, fig7)
    write_text(path, claims_markdown(found, scale_name))
    return found


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", type=Path, help="paper_figures.py's --out folder")
    parser.add_argument("--scale", default="small", help="the scale whose runs to read: OUT/runs-SCALE (default small)")
    args = parser.parse_args(argv)
    runs = args.out / f"runs-{args.scale}"
    try:
        fig4, _ = load_finished(runs / "fig4")
        fig7, _ = load_finished(runs / "fig7")
    except ValueError as e:
        parser.error(str(e))
    write_claims(fig4, fig7, args.out / "claims.md", args.scale)
    print(f"wrote {args.out / 'claims.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
