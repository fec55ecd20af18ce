"""examples/paper_claims.py: the measures and verdict rules of the paper's claims, each claim's
rows on made-up runs whose answer is known, and the committed ``claims.md`` of the small-scale
figures is what the rules give for its runs."""

from __future__ import annotations

import math
import re
import shutil
from pathlib import Path

import pytest

import paper_claims  # examples/ is on sys.path (conftest.py)
from optimizers.common.storage.records import Comparison, RunResult
from optimizers.common.storage.results import write_jsonl

SMALL = Path(__file__).resolve().parent.parent / "experiments" / "paper-figures-small"


def test_backsliding_sums_the_falls_and_drawdown_takes_the_deepest_each_over_the_peak():
    assert paper_claims.backsliding([1.0, 2.0, 3.0]) == paper_claims.drawdown([1.0, 2.0, 3.0]) == 0.0
    curve = [1.0, 4.0, 2.0, 3.0, 2.5, 1.5]
    assert paper_claims.backsliding(curve) == pytest.approx((2.0 + 0.5 + 1.0) / 4.0)
    assert paper_claims.drawdown(curve) == pytest.approx((4.0 - 1.5) / 4.0)
    for measure in (paper_claims.backsliding, paper_claims.drawdown):
        assert math.isnan(measure([1.0]))
        assert math.isnan(measure([-1.0, -2.0]))  # no positive peak to measure against


def _judged(*found):
    return paper_claims.judge(found)


FIVE_ABOVE, FIVE_BELOW = ("A", [3.0, 4.0, 5.0, 6.0, 7.0]), ("B", [1.0, 1.5, 2.0, 2.5, 2.8])


def test_a_claim_between_variants_holds_only_at_an_adjusted_two_sided_p_of_the_level():
    (f,) = _judged(paper_claims.between("c", "m", FIVE_ABOVE, FIVE_BELOW, higher=True))
    assert f.verdict == "holds" and f.p_value == pytest.approx(2 / 252) == f.p_adjusted  # a family of one
    assert f.p_improvement.value == 1.0 and f.ratio == pytest.approx(5.0 / 2.0)
    (f,) = _judged(paper_claims.between("c", "m", FIVE_ABOVE, FIVE_BELOW, higher=False))
    assert f.verdict == "separated the other way"
    # every run above every run, but 3 against 3: two-sided p 0.1, never 0.05
    (f,) = _judged(paper_claims.between("c", "m", ("A", [3.0, 4.0, 5.0]), ("B", [1.0, 2.0, 2.5]), higher=True))
    assert (f.p_value, f.verdict) == (pytest.approx(0.1), "not separated (3 and 3 runs: p >= 0.1)")
    (f,) = _judged(paper_claims.between("c", "m", ("A", [3.0, 4.0, 5.0]), ("B", [2.0, float("nan")]), higher=True))
    assert f.verdict == "not judged: 3 and 1 finished runs (2 each needed)"  # NaN: not a run's value


def test_holms_correction_runs_over_the_rows_judged_together():
    """Seven clean rows of 5 runs against 5 (p = 0.0079 each) are too many for 0.05: Holm asks the
    smallest for 0.05 / 7 = 0.00714; three are not (3 x 0.0079 = 0.024); a row not judged is not counted."""
    clean = paper_claims.between("c", "m", FIVE_ABOVE, FIVE_BELOW, higher=True)
    skipped = paper_claims.between("c", "m", FIVE_ABOVE, ("B", [1.0]), higher=True)
    seven = _judged(*[clean] * 7, skipped)
    assert all(f.p_adjusted == pytest.approx(7 * 2 / 252) for f in seven[:7])
    assert seven[0].verdict == "not separated (5 and 5 runs: p >= 0.0079; the smallest of 7 rows needs 0.00714)"
    assert seven[7].verdict.startswith("not judged") and math.isnan(seven[7].p_adjusted)
    assert [f.verdict for f in _judged(*[clean] * 3, skipped)][:3] == ["holds"] * 3


def test_ties_count_half_and_a_zero_median_has_no_ratio():
    f = paper_claims.between("c", "m", ("A", [3.0, 4.0, 5.0]), ("B", [1.0, 2.0]), higher=True)
    assert f.p_value == pytest.approx(2 / 10)  # two-sided: twice the smallest one-sided p of 3 against 2
    (tied,) = _judged(paper_claims.between("c", "m", ("A", [0.0, 0.0, 0.0]), ("B", [0.0, 0.0, 0.0]), higher=False))
    assert tied.verdict == "not separated (3 and 3 runs: p >= 0.1)" and tied.p_value == pytest.approx(1.0)
    assert math.isnan(tied.ratio)  # no ratio of zero medians


def test_size_words_say_when_the_direction_holds_and_the_size_does_not():
    b = ("B", [1.0, 1.05, 1.1, 1.15, 1.2])
    kw = {"higher": True, "size": paper_claims.ABOUT_TWICE, "size_words": "about twice"}
    twice = [2.0, 2.1, 2.2, 2.3, 2.4]
    assert _judged(paper_claims.between("c", "m", ("A", twice), b, **kw))[0].verdict == "holds, about twice"
    assert _judged(paper_claims.between("c", "m", ("A", [3 * x for x in twice]), b, **kw))[0].verdict \
        == "holds, but not about twice (ratio 6.00; about twice: 1.5 to 2.5)"
    negative = paper_claims.between("c", "m", ("A", [-2.0, -1.8, -1.5, -1.2, -1.0]),
                                    ("B", [-4.0, -3.5, -3.0, -2.8, -2.5]), **kw)
    assert _judged(negative)[0].verdict == "holds, size not judged (no ratio of medians: about twice needs both > 0)"
    # not separated: no size words, the ratio is in its column
    assert _judged(paper_claims.between("c", "m", ("A", twice[:3]), ("B", b[1][:3]), **kw))[0].verdict \
        == "not separated (3 and 3 runs: p >= 0.1)"


def test_within_runs_a_rise_holds_only_in_every_run_and_at_the_level():
    (f,) = _judged(paper_claims.within("c", "m", "A", [(1.0, 2.0), (1.0, 3.0), (2.0, 2.5)]))
    assert f.verdict == "not separated (rises in 3 of 3 runs; 3 runs: p >= 0.25)"
    assert f.p_value == pytest.approx(2 / 8)  # two-sided sign test
    (f,) = _judged(paper_claims.within("c", "m", "A", [(1.0, 2.0), (3.0, 3.0), (1.0, 1.5)]))
    assert f.verdict == "not separated (rises in 2 of 3 runs; 3 runs: p >= 0.25)" and f.p_value == pytest.approx(1.0)
    (f,) = _judged(paper_claims.within("c", "m", "A", [(1.0, 2.0 + i) for i in range(6)]))
    assert (f.p_value, f.verdict) == (pytest.approx(2 / 64), "holds")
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
    """Made-up runs built so that every claim holds: each row names the right A and B, reads the
    right measure and finds the claimed direction. It takes the seeds the 14 rows' family needs
    (Holm: the smallest p at most 0.05 / 14 = 0.00357): 6 runs a Fig. 7 variant (2 / C(12, 6) =
    0.0022; 5 give 0.0079) and 10 of Fig. 4 (sign test 2 / 2^10 = 0.002; 9 give 0.0039)."""
    rising, slipping = [1.0, 2.0, 3.0, 4.0], [1.0, 3.0, 2.0, 4.0]
    fig4 = _comparison(tmp_path / "fig4", {"ga:distance": [([0.5, 1.0, 2.0], 0.0)] * 10})
    level = {"ga:efficiency": 1.0, "ga:annealed": 2.0, "ga:integral": 4.0, "ga:symmetric": 3.5,
             "ga:antisymmetric": 3.6}
    fig7 = _comparison(tmp_path / "fig7", {
        label: [([x * scale * (1 + 0.01 * seed) for x in (slipping if label == "ga:efficiency" else rising)],
                 scale * (1 + 0.01 * seed)) for seed in range(6)]
        for label, scale in level.items()}, failed=("ga:annealed",))
    found = {(f.claim, f.measure): f for f in paper_claims.findings(fig4, fig7)}
    assert len(found) == 14
    for f in found.values():
        assert f.verdict.startswith("holds") and f.p_adjusted <= 0.05, (f.claim, f.measure, f.verdict)
    slides = found["Fig. 7: annealing slides backwards less",
                   "backsliding: sum of the population mean's falls, over its peak"]
    assert (slides.a, slides.b) == ("ga:efficiency", "ga:annealed") and slides.b_values == [0.0] * 6
    # Holm, step-down: the two Fig. 4 rows' p (2/1024) come first, 14 x 2/1024 carries over to the rest
    assert slides.p_value == pytest.approx(2 / 924) and slides.p_adjusted == pytest.approx(14 * 2 / 1024)
    twice = found["Fig. 7: integral frequencies about twice as efficient", "final evaluation of the best"]
    assert (twice.a, twice.b, twice.verdict) == ("ga:integral", "ga:annealed", "holds, about twice")
    assert twice.a_values == pytest.approx([4.0, 4.04, 4.08, 4.12, 4.16, 4.2])  # the final evaluations, not the curves
    worse = found["§4: symmetric slightly worse", "final population mean"]
    assert (worse.a, worse.b, worse.verdict) == ("ga:symmetric", "ga:integral", "holds, slightly worse")
    rise = found["Fig. 4: the fitness increases", "population mean distance, m"]
    assert rise.a_values == [2.0] * 10 and rise.b_values == [0.5] * 10 and rise.p_value == pytest.approx(2 / 1024)
    assert paper_claims.left_out(fig4, fig7, unfinished=["ga-integral-seed5"]) == [
        "ga-annealed-seed9 (failed)", "ga-integral-seed5 (unfinished)"]


def test_committed_small_scale_claims_are_what_the_rules_give_for_its_runs(tmp_path):
    """experiments/paper-figures-small/claims.md, which its README quotes, is regenerated from
    the committed runs, writing no other file."""
    copy = tmp_path / "small"
    shutil.copytree(SMALL, copy)
    (copy / "claims.md").unlink()
    assert paper_claims.main([str(copy)]) == 0
    assert (copy / "claims.md").read_text() == (SMALL / "claims.md").read_text()
    written = {p.relative_to(copy) for p in copy.rglob("*") if p.is_file()}
    assert written == {p.relative_to(SMALL) for p in SMALL.rglob("*") if p.is_file()}


@pytest.mark.parametrize("folder", ["paper-figures-small", "paper-figures"])
def test_the_campaign_readme_quotes_the_committed_claims_row_for_row(folder):
    """Each campaign's README gives each claims row's ratio, p, Holm-adjusted p and verdict as
    its committed claims.md has them."""
    readme = (SMALL.parent / folder / "README.md").read_text()
    claims = SMALL.parent / folder / "claims.md"
    for line in claims.read_text().splitlines():
        if line.startswith("| ") and not line.startswith("| claim"):
            c = [cell.strip() for cell in line.strip().strip("|").split("|")]
            assert f"| {c[0]} | {c[1]} | {c[4]} | {c[6]} | {c[7]} | {c[8]} |" in readme, c


def _claims_rows(folder: Path) -> list[list[str]]:
    return [[cell.strip() for cell in line.strip().strip("|").split("|")]
            for line in (folder / "claims.md").read_text().splitlines()
            if line.startswith("| ") and not line.startswith("| claim")]


def test_the_readme_brief_of_the_paper_figures_says_what_their_claims_md_says():
    """The results in brief (README and the site's home) on the paper-scale figures: the runs a
    variant, whether any claim is separated, and the integral-frequency ratios, each as the
    committed claims.md has them."""
    rows = _claims_rows(SMALL.parent / "paper-figures")
    runs = {int(n) for c in rows for n in re.findall(r"\(n=(\d+)\)", c[2] + c[3])}
    twice = [float(c[4]) for c in rows if c[0].startswith("Fig. 7: integral frequencies about twice")]
    root = SMALL.parent.parent
    for page in (root / "README.md", root / "docs" / "index.md"):
        text = page.read_text()
        brief = text[text.index("- **The paper's figures at its scale**"):]
        brief = " ".join(brief[:brief.index("\n- **", 1)].split())
        assert runs == {3} and "3 runs a variant" in brief, (page, runs)
        if not any(c[8].startswith("holds") for c in rows):
            assert "none of the paper's claims" in brief and "is separated after Holm's correction" in brief
        assert f"{min(twice):.2f}x to {max(twice):.2f}x higher" in brief, (page, twice)
