"""examples/paper_claims.py: the measures and verdict rules of the paper's claims, each claim's
rows on made-up runs whose answer is known, and the committed ``claims.md`` of the small-scale
figures is what the rules give for its runs."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pytest

import paper_claims  # examples/ is on sys.path (conftest.py)
from optimizers.common.records import Comparison, RunResult
from optimizers.common.results import write_jsonl

SMALL = Path(__file__).resolve().parent.parent / "experiments" / "paper-figures-small"


def test_backsliding_sums_the_falls_and_drawdown_takes_the_deepest_each_over_the_peak():
    assert paper_claims.backsliding([1.0, 2.0, 3.0]) == paper_claims.drawdown([1.0, 2.0, 3.0]) == 0.0
    curve = [1.0, 4.0, 2.0, 3.0, 2.5, 1.5]
    assert paper_claims.backsliding(curve) == pytest.approx((2.0 + 0.5 + 1.0) / 4.0)
    assert paper_claims.drawdown(curve) == pytest.approx((4.0 - 1.5) / 4.0)
    for measure in (paper_claims.backsliding, paper_claims.drawdown):
        assert math.isnan(measure([1.0]))
        assert math.isnan(measure([-1.0, -2.0]))  # no positive peak to measure against


def test_a_claim_between_variants_holds_only_when_every_run_beats_every_run_at_three_seeds():
    a = ("A", [3.0, 4.0, 5.0])
    f = paper_claims.between("c", "m", a, ("B", [1.0, 2.0, 2.5]), higher=True)
    assert f.verdict == "holds" and f.p_value == pytest.approx(1 / 20) and f.ratio == pytest.approx(2.0)
    assert f.p_improvement.value == 1.0
    f = paper_claims.between("c", "m", a, ("B", [1.0, 2.0, 3.5]), higher=True)  # one pair of nine lost
    assert f.verdict == "leans (p > 0.05)" and f.p_value == pytest.approx(2 / 20)
    f = paper_claims.between("c", "m", a, ("B", [1.0, 2.0, 2.5]), higher=False)
    assert f.verdict == "does not hold"
    f = paper_claims.between("c", "m", a, ("B", [2.0, float("nan")]), higher=True)  # NaN: not a run's value
    assert f.verdict == "not judged: 3 and 1 finished runs (2 each needed)"


def test_too_few_runs_to_reach_the_level_are_named_and_ties_count_half():
    f = paper_claims.between("c", "m", ("A", [3.0, 4.0, 5.0]), ("B", [1.0, 2.0]), higher=True)
    assert f.p_value == pytest.approx(1 / 10)  # the smallest p for 3 runs against 2
    assert f.verdict == "leans (with 3 and 2 runs p cannot go below 0.1)"
    tied = paper_claims.between("c", "m", ("A", [0.0, 0.0, 0.0]), ("B", [0.0, 0.0, 0.0]), higher=False)
    assert tied.verdict == "does not hold" and tied.p_value == pytest.approx(1.0)
    assert math.isnan(tied.ratio)  # no ratio of zero medians


def test_size_words_say_when_the_direction_holds_and_the_size_does_not():
    b = ("B", [1.0, 1.1, 1.2])
    kw = {"higher": True, "size": paper_claims.ABOUT_TWICE, "size_words": "about twice"}
    assert paper_claims.between("c", "m", ("A", [2.0, 2.2, 2.4]), b, **kw).verdict == "holds, about twice"
    assert paper_claims.between("c", "m", ("A", [3.0, 3.3, 3.6]), b, **kw).verdict \
        == "holds, but not about twice (ratio 3.00; about twice: 1.5 to 2.5)"
    negative = paper_claims.between("c", "m", ("A", [-2.0, -1.5, -1.0]), ("B", [-4.0, -3.0, -2.5]), **kw)
    assert negative.verdict == "holds, size not judged (no ratio of medians: about twice needs both > 0)"


def test_within_runs_a_rise_must_hold_in_every_run():
    f = paper_claims.within("c", "m", "A", [(1.0, 2.0), (1.0, 3.0), (2.0, 2.5)])
    assert f.verdict == "holds in every run (3 of 3; sign test not significant at 0.05)"
    assert f.p_value == pytest.approx(1 / 8)
    f = paper_claims.within("c", "m", "A", [(1.0, 2.0), (3.0, 3.0), (1.0, 1.5)])
    assert f.verdict == "does not hold: rises in 2 of 3 runs" and f.p_value == pytest.approx(0.5)
    assert paper_claims.within("c", "m", "A", [(1.0, 2.0)]).verdict == "not judged: 1 finished run(s) (2 needed)"


def _comparison(root: Path, runs: dict[str, list[tuple[list[float], float]]], failed: tuple[str, ...] = ()
                ) -> Comparison:
    """A comparison of made-up finished runs: per label, each run's population means over
    generations and its final fitness; ``failed`` labels add one failed run each."""
    results, final = [], {}
    for label, seeds in runs.items():
        for seed, (means, fitness) in enumerate(seeds):
            run_dir = root / f"{label.replace(':', '-')}-seed{seed}"
            run_dir.mkdir(parents=True)
            write_jsonl(run_dir / "curve.jsonl", [{"generation": g + 1, "best": max(means[:g + 1]),
                                                   "population_mean": m} for g, m in enumerate(means)])
            results.append(RunResult(label, seed, run_dir, "done", fitness))
            final[run_dir.name] = {"fitness": fitness}
    for label in failed:
        results.append(RunResult(label, 9, root / f"{label.replace(':', '-')}-seed9", "failed", error="boom"))
    return Comparison(results, final, root)


def test_each_claim_compares_the_variants_the_paper_names_in_the_claimed_direction(tmp_path):
    """Made-up runs built so that every claim holds by its main measure: each row names the
    right A and B, reads the right measure and finds the claimed direction."""
    rising, slipping = [1.0, 2.0, 3.0, 4.0], [1.0, 3.0, 2.0, 4.0]
    fig4 = _comparison(tmp_path / "fig4", {"ga:distance": [([0.5, 1.0, 2.0], 0.0)] * 3})
    level = {"ga:efficiency": 1.0, "ga:annealed": 2.0, "ga:integral": 4.0, "ga:symmetric": 3.5,
             "ga:antisymmetric": 3.6}
    fig7 = _comparison(tmp_path / "fig7", {
        label: [([x * scale * (1 + 0.01 * seed) for x in (slipping if label == "ga:efficiency" else rising)],
                 scale * (1 + 0.01 * seed)) for seed in range(3)]
        for label, scale in level.items()}, failed=("ga:annealed",))
    found = {(f.claim, f.measure): f for f in paper_claims.findings(fig4, fig7)}
    assert len(found) == 14
    for f in found.values():
        assert not f.verdict.startswith(("does not hold", "not judged")), (f.claim, f.measure, f.verdict)
    slides = found["Fig. 7: annealing slides backwards less",
                   "backsliding: sum of the population mean's falls, over its peak"]
    assert (slides.a, slides.b) == ("ga:efficiency", "ga:annealed") and slides.b_values == [0.0] * 3
    twice = found["Fig. 7: integral frequencies about twice as efficient", "final evaluation of the best"]
    assert (twice.a, twice.b, twice.verdict) == ("ga:integral", "ga:annealed", "holds, about twice")
    assert twice.a_values == pytest.approx([4.0, 4.04, 4.08])  # from the final evaluations, not the curves
    worse = found["§4: symmetric slightly worse", "final population mean"]
    assert (worse.a, worse.b, worse.verdict) == ("ga:symmetric", "ga:integral", "holds, slightly worse")
    rise = found["Fig. 4: the fitness increases", "population mean distance, m"]
    assert rise.a_values == [2.0] * 3 and rise.b_values == [0.5] * 3
    assert paper_claims.left_out(fig4, fig7, unfinished=["ga-integral-seed5"]) == [
        "ga-annealed-seed9 (failed)", "ga-integral-seed5 (unfinished)"]


def test_committed_small_scale_claims_are_what_the_rules_give_for_its_runs(tmp_path):
    """experiments/paper-figures-small/claims.md, which the README quotes, is regenerated from
    the committed runs, writing no other file."""
    copy = tmp_path / "small"
    shutil.copytree(SMALL, copy)
    (copy / "claims.md").unlink()
    assert paper_claims.main([str(copy)]) == 0
    assert (copy / "claims.md").read_text() == (SMALL / "claims.md").read_text()
    written = {p.relative_to(copy) for p in copy.rglob("*") if p.is_file()}
    assert written == {p.relative_to(SMALL) for p in SMALL.rglob("*") if p.is_file()}


def test_the_readme_quotes_the_committed_small_scale_claims_row_for_row():
    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text()
    for line in (SMALL / "claims.md").read_text().splitlines():
        if line.startswith("| ") and not line.startswith("| claim"):
            c = [cell.strip() for cell in line.strip().strip("|").split("|")]
            assert f"| {c[0]} | {c[1]} | {c[4]} | {c[6]} | {c[7]} |" in readme, c
