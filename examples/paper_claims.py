"""The paper's claims about its two figures, each measured on ``paper_figures.py``'s runs and
judged by a stated rule: ``claims.md``.

    python examples/paper_claims.py experiments/paper-figures-small              # runs-small
    python examples/paper_claims.py experiments/paper-figures --scale paper      # runs-paper

``paper_figures.py`` writes the same file after its runs. This script reads the finished run
folders of both figures and their ``final.json``, and runs nothing; ``claims.md`` lists the runs
it left out: unfinished, failed, or not yet evaluated.

The claims (Rosen 2008, §3 and §4), and what measures each here:

1. Fig. 4, "the evolution was clearly working, as shown by the increasing fitness": the best
   distance so far, and the population's mean distance, of each ``ga:distance`` run at its last
   generation against its first. (The best so far cannot fall, survivors keeping their fitness:
   that row fails only if no offspring ever beats the first generation. The mean can fall.)
2. Fig. 7, red against orange, annealing "seemed to prevent the fitness function from sliding
   backwards as much": two measures of the population mean's backsliding (below), of
   ``ga:efficiency`` against ``ga:annealed``. §4, annealing "greatly improved the learning
   rate": the population mean averaged over all generations (the area under Fig. 7's curve,
   over its length), the final population mean, and the final evaluation of each run's best.
3. Fig. 7, green, integral frequencies: "the evolution proceeded much faster, reaching an end
   result that was about twice as efficient as before": ``ga:integral`` against ``ga:annealed``,
   the variant it adds to (``ga:integral`` is annealed too), by the population mean averaged
   over generations (faster), the final population mean (Fig. 7's end) and the final
   evaluation of each run's best.
4. Fig. 7, purple and light blue, symmetry and antisymmetry "resulted in slightly worse
   solutions" (§4): ``ga:symmetric`` and ``ga:antisymmetric`` against ``ga:integral``, which they
   add to, by the final population mean and the final evaluation of the best.

The paper defines none of these measures or rules; they are chosen here:

* **Backsliding** of a curve, two ways: the sum of its falls from one generation to the next,
  and its largest fall below an earlier peak; each as a fraction of its highest value (0: it
  never falls). The first counts every slip, noise included; the second only the deepest.
* **Between variants** (claims 2 to 4): each variant's runs give a median [interquartile
  range] (n runs); the ratio is of medians (undefined unless both are > 0); P(A > B) is the
  probability of improvement over pairs of runs with its 95 % bootstrap interval, as in
  ``summary.md`` (:mod:`optimizers.common.intervals`); p is the exact one-sided permutation test
  of P(A > B) in the claimed direction (the Mann-Whitney test, ties handled exactly; one-sided
  since the paper named the direction, where ``summary.md``'s test of two optimisers, whose
  direction is read off the runs, is two-sided). The claim
  **holds** when the medians lie the claimed way and p <= ``ALPHA``; it **leans** when the
  medians lie the claimed way and p > ``ALPHA``; otherwise it **does not hold**. With 3 runs a
  variant the smallest p is 1/20 = 0.05, reached only when every run of one beats every run of
  the other; with fewer runs a claim cannot hold, and its verdict says so. Each row is a test
  of its own at ``ALPHA``, with no correction for the number of rows.
* **Within runs** (claim 1): the claim holds when the measure rises in every run, of at least
  ``MIN_RUNS``; p is the one-sided sign test (3 rising runs of 3: p = 1/8, not significant).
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
from optimizers.common.intervals import (CONFIDENCE, Interval, improvement_intervals, permutation_p, reaches,
                                         smallest_p)
from optimizers.common.report import final_scores
from optimizers.common.results import write_text

ALPHA = 0.05
"""Largest one-sided p at which a claim holds."""
MIN_RUNS = 2
"""Fewest finished runs a variant (or Fig. 4) needs for a claim to be judged at all."""
ABOUT_TWICE = (1.5, 2.5)
"""The ratios that are "about twice" (claim 3): from 1.5 up to, not including, 2.5."""
SLIGHTLY_LOWER = (0.8, 1.0)
"""The ratios that are "slightly worse" (claim 4): lower, by less than a fifth."""

Curve = list[dict[str, Any]]


def _peak(values: Sequence[float]) -> tuple[np.ndarray, float]:
    y = np.asarray(values, dtype=float)
    return y, float(np.max(y)) if len(y) else math.nan


def backsliding(values: Sequence[float]) -> float:
    """The sum of a curve's falls from one point to the next, as a fraction of its highest value
    (NaN for fewer than 2 points or no positive peak)."""
    y, peak = _peak(values)
    if len(y) < 2 or not peak > 0:
        return math.nan
    return float(np.clip(y[:-1] - y[1:], 0, None).sum() / peak)


def drawdown(values: Sequence[float]) -> float:
    """A curve's largest fall below an earlier peak, as a fraction of its highest value."""
    y, peak = _peak(values)
    if len(y) < 2 or not peak > 0:
        return math.nan
    return float((np.maximum.accumulate(y) - y).max() / peak)


@dataclass(frozen=True)
class Finding:
    """One claim measured: A against B, the statistics and the verdict."""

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
    return f"{med:.4g} [{q1:.4g}, {q3:.4g}] (n={len(values)})"


def _ratio(a: Sequence[float], b: Sequence[float]) -> float:
    """The ratio of medians; NaN unless both are > 0 (a ratio of a negative is no size)."""
    ma, mb = float(np.median(a)), float(np.median(b))
    return ma / mb if ma > 0 and mb > 0 else math.nan


def _size(ratio: float, size: tuple[float, float] | None, words: str) -> str:
    if size is None:
        return ""
    if not math.isfinite(ratio):
        return f", size not judged (no ratio of medians: {words} needs both > 0)"
    if size[0] <= ratio < size[1]:
        return f", {words}"
    return f", but not {words} (ratio {ratio:.2f}; {words}: {size[0]:g} to {size[1]:g})"


def _finite(values: Sequence[float]) -> list[float]:
    return [float(v) for v in values if math.isfinite(v)]


def between(claim: str, measure: str, a: tuple[str, Sequence[float]], b: tuple[str, Sequence[float]], higher: bool,
            size: tuple[float, float] | None = None, size_words: str = "") -> Finding:
    """Claim: A's values are higher than B's (``higher``) or lower; judged as the module says."""
    (a_label, x), (b_label, y) = (a[0], _finite(a[1])), (b[0], _finite(b[1]))
    if len(x) < MIN_RUNS or len(y) < MIN_RUNS:
        return Finding(claim, measure, a_label, b_label, x, y, math.nan, None, math.nan,
                       f"not judged: {len(x)} and {len(y)} finished runs ({MIN_RUNS} each needed)")
    ratio = _ratio(x, y)
    p_improvement = improvement_intervals({a_label: x, b_label: y})[a_label, b_label]
    p_value = permutation_p(x, y, "greater" if higher else "less")  # the paper named the direction
    lowest = smallest_p(len(x), len(y), "greater")
    claimed_way = np.median(x) > np.median(y) if higher else np.median(x) < np.median(y)
    if not claimed_way:
        verdict = "does not hold"
    elif reaches(p_value, ALPHA):
        verdict = "holds" + _size(ratio, size, size_words)
    elif not reaches(lowest, ALPHA):
        verdict = (f"leans (with {len(x)} and {len(y)} runs p cannot go below {lowest:.2g})"
                   + _size(ratio, size, size_words))
    else:
        verdict = f"leans (p > {ALPHA:g})" + _size(ratio, size, size_words)
    return Finding(claim, measure, a_label, b_label, x, y, ratio, p_improvement, p_value, verdict)


def within(claim: str, measure: str, label: str, pairs: Sequence[tuple[float, float]]) -> Finding:
    """Claim: in each run the measure is higher at the last generation than at the first."""
    from scipy import stats

    pairs = [(a, b) for a, b in pairs if math.isfinite(a) and math.isfinite(b)]
    first, last = [p[0] for p in pairs], [p[1] for p in pairs]
    a, b = f"{label}, last generation", "first generation"
    if len(pairs) < MIN_RUNS:
        return Finding(claim, measure, a, b, last, first, math.nan, None, math.nan,
                       f"not judged: {len(pairs)} finished run(s) ({MIN_RUNS} needed)")
    rising = sum(after > before for before, after in pairs)
    p_value = float(stats.binomtest(rising, len(pairs), 0.5, alternative="greater").pvalue)
    significance = "significant" if reaches(p_value, ALPHA) else "not significant"
    verdict = (f"holds in every run ({rising} of {len(pairs)}; sign test {significance} at {ALPHA:g})"
               if rising == len(pairs) else f"does not hold: rises in {rising} of {len(pairs)} runs")
    return Finding(claim, measure, a, b, last, first, _ratio(last, first), None, p_value, verdict)


def _curves(comparison: Comparison, label: str) -> list[Curve]:
    """The curves of ``label``'s finished runs (failed ones are listed by :func:`left_out`)."""
    curves = [load_curve(r.run_dir) for r in comparison.runs
              if r.label == label and r.status == "done" and (r.run_dir / "curve.jsonl").exists()]
    return [c for c in curves if c]


def _means(curve: Curve) -> list[float]:
    return [float(line["population_mean"]) for line in curve]


MEASURES: dict[str, Callable[[Curve], float]] = {
    "backsliding: sum of the population mean's falls, over its peak": lambda c: backsliding(_means(c)),
    "backsliding: the population mean's largest fall below an earlier peak, over its peak":
        lambda c: drawdown(_means(c)),
    "population mean averaged over generations": lambda c: float(np.mean(_means(c))),
    "final population mean": lambda c: _means(c)[-1],
}
"""The measures of one run's curve that the claims compare, by name."""
FINAL_BEST = "final evaluation of the best"
"""The harness's final evaluation of each run's best (``final.json``), the other measure."""


def findings(fig4: Comparison, fig7: Comparison) -> list[Finding]:
    """Every claim of the module docstring, measured on the two figures' comparisons."""
    best = final_scores(fig7)
    curves: dict[str, list[Curve]] = {}  # each variant's curves, read once

    def of(label: str, measure: str) -> tuple[str, list[float]]:
        if measure == FINAL_BEST:
            return label, best.get(label, [])
        if label not in curves:
            curves[label] = _curves(fig7, label)
        return label, [MEASURES[measure](c) for c in curves[label]]

    def rows(claim: str, a: str, b: str, measures: Sequence[str], higher: bool, **size: Any) -> list[Finding]:
        return [between(claim, m, of(a, m), of(b, m), higher, **size) for m in measures]

    fig4_curves = _curves(fig4, "ga:distance")
    out = [within("Fig. 4: the fitness increases", f"{name}, m", "ga:distance",
                  [(float(c[0][key]), float(c[-1][key])) for c in fig4_curves])
           for key, name in (("best", "best distance so far"), ("population_mean", "population mean distance"))]
    backslides = [m for m in MEASURES if m.startswith("backsliding")]
    out += rows("Fig. 7: annealing slides backwards less", "ga:efficiency", "ga:annealed", backslides, higher=True)
    out += rows("§4: annealing improves the learning rate", "ga:annealed", "ga:efficiency",
                ["population mean averaged over generations", "final population mean", FINAL_BEST], higher=True)
    out += rows("§3: integral frequencies evolve much faster", "ga:integral", "ga:annealed",
                ["population mean averaged over generations"], higher=True)
    out += rows("Fig. 7: integral frequencies about twice as efficient", "ga:integral", "ga:annealed",
                ["final population mean", FINAL_BEST], higher=True, size=ABOUT_TWICE, size_words="about twice")
    for preset in ("symmetric", "antisymmetric"):
        out += rows(f"§4: {preset} slightly worse", f"ga:{preset}", "ga:integral", ["final population mean", FINAL_BEST],
                    higher=False, size=SLIGHTLY_LOWER, size_words="slightly worse")
    return out


def left_out(*comparisons: Comparison, unfinished: Sequence[str] = ()) -> list[str]:
    """The run folders the claims do not use: failed runs, finished runs without a final
    evaluation, and ``unfinished`` (names of folders with no result yet)."""
    names = [f"{r.run_dir.name} (failed)" for c in comparisons for r in c.runs if r.status != "done"]
    names += [f"{r.run_dir.name} (no final evaluation)" for c in comparisons for r in c.runs
              if r.status == "done" and r.run_dir.name not in c.final]
    return names + [f"{name} (unfinished)" for name in unfinished]


def _p_cell(p: Interval | None) -> str:
    return "-" if p is None else f"{p.value:.2f} [{p.low:.2f}, {p.high:.2f}]"


TABLE_HEAD = [f"| claim | measure | A | B | A / B | P(A > B) [{CONFIDENCE:.0%} CI] | p | verdict |",
              "|---|---|---|---|---|---|---|---|"]
"""The head of a table of findings (``claims.md``, ``campaign_verdict.py``'s ``verdict.md``)."""


def finding_row(f: Finding) -> str:
    """One finding as a row under ``TABLE_HEAD``."""
    return (f"| {f.claim} | {f.measure} | {f.a}: {_median_iqr(f.a_values)} | {f.b}: {_median_iqr(f.b_values)} "
            f"| {f.ratio:.2f} | {_p_cell(f.p_improvement)} | {f.p_value:.3g} | {f.verdict} |")


def claims_markdown(found: Sequence[Finding], scale_name: str, omitted: Sequence[str] = ()) -> str:
    """``claims.md``: a row per finding, the runs left out, then the rules it was judged by."""
    lines = [f"The paper's claims measured on this folder's runs ({scale_name} scale); rules in "
             "`examples/paper_claims.py`. Values: median [IQR] (n runs).", "", *TABLE_HEAD]
    lines += [finding_row(f) for f in found]
    lines += ["", "Runs left out: " + (", ".join(omitted) if omitted else "none") + ".",
              "", f"Between variants a claim holds when the medians lie the claimed way and the exact one-sided "
                  f"permutation (Mann-Whitney) p <= {ALPHA:g}, leans when they lie that way with a larger p; "
                  "each row is its own test, with no correction for the number of rows. Within runs (Fig. 4) "
                  f"it holds when the measure rises in every run (p: one-sided sign test). \"About twice\": "
                  f"{ABOUT_TWICE[0]:g} to {ABOUT_TWICE[1]:g}; \"slightly worse\": {SLIGHTLY_LOWER[0]:g} to "
                  f"{SLIGHTLY_LOWER[1]:g}. Backsliding: the population mean's falls from one generation to the next "
                  "summed, or its largest fall below an earlier peak, over its peak."]
    return "\n".join(lines) + "\n"


def write_claims(fig4: Comparison, fig7: Comparison, path: Path, scale_name: str,
                 unfinished: Sequence[str] = ()) -> list[Finding]:
    found = findings(fig4, fig7)
    write_text(path, claims_markdown(found, scale_name, left_out(fig4, fig7, unfinished=unfinished)))
    return found


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", type=Path, help="paper_figures.py's --out folder")
    parser.add_argument("--scale", default="small", help="the scale whose runs to read: OUT/runs-SCALE (default small)")
    args = parser.parse_args(argv)
    runs = args.out / f"runs-{args.scale}"
    try:
        # evaluate_missing=False: the figures' campaign may be evaluating a run that just finished
        fig4, unfinished4 = load_finished(runs / "fig4", evaluate_missing=False)
        fig7, unfinished7 = load_finished(runs / "fig7", evaluate_missing=False)
    except ValueError as e:
        parser.error(str(e))
    write_claims(fig4, fig7, args.out / "claims.md", args.scale, unfinished=unfinished4 + unfinished7)
    print(f"wrote {args.out / 'claims.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
