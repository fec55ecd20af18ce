"""examples/paper_claims.py: the measures and verdict rules of the paper's claims, and the
committed ``claims.md`` of the small-scale figures is what the rules give for its runs."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pytest

import paper_claims  # examples/ is on sys.path (conftest.py)

SMALL = Path(__file__).resolve().parent.parent / "experiments" / "paper-figures-small"


def test_backsliding_is_the_sum_of_falls_over_the_peak():
    assert paper_claims.backsliding([1.0, 2.0, 3.0]) == 0.0
    assert paper_claims.backsliding([1.0, 4.0, 2.0, 3.0, 2.0]) == pytest.approx((2.0 + 1.0) / 4.0)
    assert math.isnan(paper_claims.backsliding([1.0]))
    assert math.isnan(paper_claims.backsliding([-1.0, -2.0]))  # no positive peak to measure against


def test_a_claim_between_variants_holds_only_when_every_run_beats_every_run_at_three_seeds():
    a = ("A", [3.0, 4.0, 5.0])
    f = paper_claims.between("c", "m", a, ("B", [1.0, 2.0, 2.5]), higher=True)
    assert f.verdict == "holds" and f.p_value == pytest.approx(1 / 20) and f.ratio == pytest.approx(2.0)
    f = paper_claims.between("c", "m", a, ("B", [1.0, 2.0, 3.5]), higher=True)  # one pair of nine lost
    assert f.verdict == "leans (p > 0.05)" and f.p_value == pytest.approx(2 / 20)
    f = paper_claims.between("c", "m", a, ("B", [1.0, 2.0, 2.5]), higher=False)
    assert f.verdict == "does not hold"
    f = paper_claims.between("c", "m", a, ("B", [2.0]), higher=True)
    assert f.verdict == "not judged: 3 and 1 finished runs (2 each needed)"


def test_size_words_say_when_the_direction_holds_and_the_size_does_not():
    b = ("B", [1.0, 1.1, 1.2])
    twice = paper_claims.between("c", "m", ("A", [2.0, 2.2, 2.4]), b, higher=True, size=paper_claims.ABOUT_TWICE,
                                 size_words="about twice")
    assert twice.verdict == "holds, about twice"
    thrice = paper_claims.between("c", "m", ("A", [3.0, 3.3, 3.6]), b, higher=True, size=paper_claims.ABOUT_TWICE,
                                  size_words="about twice")
    assert thrice.verdict == "holds, but not about twice (ratio 3.00; about twice: 1.5 to 2.5)"


def test_within_runs_a_rise_must_hold_in_every_run():
    assert paper_claims.within("c", "m", "A", [(1.0, 2.0), (1.0, 3.0)]).verdict == "holds: rises in every run (2 of 2)"
    f = paper_claims.within("c", "m", "A", [(1.0, 2.0), (3.0, 3.0), (1.0, 1.5)])
    assert f.verdict == "does not hold: rises in 2 of 3 runs" and f.p_value == pytest.approx(0.5)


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
