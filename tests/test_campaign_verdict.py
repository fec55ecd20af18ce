"""examples/campaign_verdict.py on committed comparisons: a claim stated with its direction is
judged one-sided on the final and the robust fitness, runs missing from a measure are named,
bad claims are refused with the accepted form, and the README states the paper-budget claims
the script judges."""

from __future__ import annotations

import json
import re
import shutil
from pathlib import Path

import pytest

import campaign_verdict  # examples/ is on sys.path (conftest.py)

ROOT = Path(__file__).resolve().parent.parent
QUICK, ROBUST = ROOT / "experiments" / "quick-paper", ROOT / "experiments" / "quick-robust"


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
    assert text.startswith("Claims given on the command line (not known to have been stated before the runs)")
    assert "| 0.05 | holds |" in text and "Runs left out: none." in text
    assert "(the verdict as stated): no: 2 of 4 rows hold." in text
    assert {p.relative_to(quick) for p in quick.rglob("*") if p.is_file()} == before | {Path("verdict.md")}


def test_medians_the_claimed_way_without_every_run_above_lean(tmp_path):
    copy = tmp_path / "quick-robust"
    shutil.copytree(ROBUST, copy)
    assert campaign_verdict.main([str(copy), "--claim", "cma > ppo"]) == 0
    assert _verdicts(copy) == [("cma > ppo", "final fitness", "leans (p > 0.05)"),
                               ("cma > ppo", "robust fitness (held-out worlds)", "does not hold")]


def test_runs_without_a_measure_or_unfinished_are_named_and_the_stated_claims_wait_for_their_runs(quick):
    final = quick / "ga-seed1" / "final.json"
    doc = json.loads(final.read_text())
    del doc["robust_fitness"]
    final.write_text(json.dumps(doc))
    (quick / "ppo-seed2" / "result.json").unlink()  # as if still running
    assert campaign_verdict.main([str(quick), "--claim", "ga > ppo"]) == 0
    assert _verdicts(quick) == [("ga > ppo", "final fitness", "leans (with 3 and 2 runs p cannot go below 0.1)"),
                                ("ga > ppo", "robust fitness (held-out worlds)",
                                 "leans (with 2 and 2 runs p cannot go below 0.17)")]
    text = (quick / "verdict.md").read_text()
    assert "Runs left out: ppo-seed2 (unfinished), ga-seed1 (no robust fitness)." in text
    # the default claims are the paper-budget campaign's: here its ga:integral has no runs
    assert campaign_verdict.main([str(quick)]) == 0
    text = (quick / "verdict.md").read_text()
    assert text.startswith("The claims stated before the baselines' paper-budget runs")
    assert "(the verdict as stated): not yet: 4 of 4 rows not judged (0 hold)." in text


@pytest.mark.parametrize("claim, message", [
    ("ga >> ppo", "a claim is 'X > Y' with two different optimiser entries; got 'ga >> ppo'"),
    ("ga > ga", "a claim is 'X > Y' with two different optimiser entries; got 'ga > ga'"),
    ("gaa > ppo", "unknown optimizer 'gaa'; available: .*ga"),
    ("ga:integrl > ppo", "unknown preset 'integrl' for optimizer 'ga'; presets: .*integral"),
])
def test_bad_claims_are_refused_naming_the_accepted_form(quick, claim, message, capsys):
    with pytest.raises(SystemExit) as e:
        campaign_verdict.main([str(quick), "--claim", claim])
    assert e.value.code == 2
    assert re.search(message, capsys.readouterr().err)
    assert not (quick / "verdict.md").exists()


def test_the_readme_states_the_claims_the_script_judges_by_default():
    readme = (ROOT / "README.md").read_text()
    stated = readme[readme.index("**The verdict, stated before the baselines' runs**"):]
    stated = stated[stated.index("The claims are"):stated.index(", each on the final fitness")]
    claims = re.findall(r"`([^`]+)`", stated)
    assert tuple(claims) == campaign_verdict.PAPER_BUDGET_CLAIMS
