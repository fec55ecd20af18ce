"""examples/campaign_verdict.py on the committed quick comparison: a claim stated with its
direction is judged one-sided on the final and the robust fitness, and bad claims are refused
with the accepted form."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

import campaign_verdict  # examples/ is on sys.path (conftest.py)

QUICK = Path(__file__).resolve().parent.parent / "experiments" / "quick-paper"


@pytest.fixture
def quick(tmp_path):
    copy = tmp_path / "quick-paper"
    shutil.copytree(QUICK, copy)
    return copy


def _verdicts(folder: Path) -> list[tuple[str, str, str]]:
    rows = [line.strip().strip("|").split(" | ") for line in (folder / "verdict.md").read_text().splitlines()
            if line.startswith("| ") and not line.startswith("| claim")]
    return [(r[0].strip(), r[1], r[-1].strip()) for r in rows]


def test_every_ga_run_above_every_ppo_run_holds_and_the_reverse_does_not(quick):
    before = {p.relative_to(quick) for p in quick.rglob("*") if p.is_file()}
    assert campaign_verdict.main([str(quick), "--claim", "ga > ppo", "--claim", "ppo > cma"]) == 0
    assert _verdicts(quick) == [("ga > ppo", "final fitness", "holds"),
                                ("ga > ppo", "robust fitness (held-out worlds)", "holds"),
                                ("ppo > cma", "final fitness", "does not hold"),
                                ("ppo > cma", "robust fitness (held-out worlds)", "does not hold")]
    text = (quick / "verdict.md").read_text()
    assert "| 0.05 | holds |" in text and "Runs left out: none." in text
    assert {p.relative_to(quick) for p in quick.rglob("*") if p.is_file()} == before | {Path("verdict.md")}


@pytest.mark.parametrize("claim, message", [
    ("ga >> ppo", "a claim is 'X > Y' with two different optimiser entries; got 'ga >> ppo'"),
    ("ga > ga", "a claim is 'X > Y' with two different optimiser entries; got 'ga > ga'"),
    ("ga:integral > ppo", "ga:integral not in .* \\(its entries: cma, ga, ppo\\)"),
])
def test_bad_claims_are_refused_naming_the_accepted_form(quick, claim, message, capsys):
    with pytest.raises(SystemExit) as e:
        campaign_verdict.main([str(quick), "--claim", claim])
    assert e.value.code == 2
    assert re.search(message, capsys.readouterr().err)
    assert not (quick / "verdict.md").exists()
