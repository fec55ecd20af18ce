"""examples/campaign_verdict.py on committed comparisons: a claim stated with its direction is
judged on the final and the robust fitness by the exact two-sided test with Holm's correction
over the verdict's rows (docs/fairness.md), runs missing from a measure are named,
bad claims are refused with the accepted form, and the fairness rule (docs/fairness.md) states
the paper-budget claims the script judges."""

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


FINAL, ROBUST_FITNESS = "final fitness (training world, replayed)", "robust fitness (out-of-sample worlds)"


def _five_seeds(folder: Path, labels: tuple[str, ...]) -> None:
    """Seeds 3 and 4 of each label, made up from seeds 0 and 1 (their final and robust fitness
    times 1.01): 5 runs a method, as the second edition's verdict has."""
    for label in labels:
        for seed, source in ((3, 0), (4, 1)):
            run = folder / f"{label}-seed{seed}"
            shutil.copytree(folder / f"{label}-seed{source}", run)
            spec = json.loads((run / "run.json").read_text())
            (run / "run.json").write_text(json.dumps({**spec, "seed": seed}))
            final = json.loads((run / "final.json").read_text())
            final.update({k: final[k] * 1.01 for k in ("fitness", "robust_fitness")})
            (run / "final.json").write_text(json.dumps(final))


def test_five_runs_each_all_above_hold_after_holms_correction_and_three_cannot(quick):
    before = {p.relative_to(quick) for p in quick.rglob("*") if p.is_file()}
    assert campaign_verdict.main([str(quick), "--claim", "ga > ppo", "--claim", "ppo > cma"]) == 0
    assert {p.relative_to(quick) for p in quick.rglob("*") if p.is_file()} == before | {Path("verdict.md")}
    not_reached = "not separated (3 and 3 runs: p >= 0.1; the smallest of 4 rows needs 0.0125)"
    assert _verdicts(quick) == [("ga > ppo", FINAL, not_reached), ("ga > ppo", ROBUST_FITNESS, not_reached),
                                ("ppo > cma", FINAL, not_reached), ("ppo > cma", ROBUST_FITNESS, not_reached)]
    text = (quick / "verdict.md").read_text()
    assert text.startswith("Claims given on the command line (not known to have been stated before the runs)")
    assert "| 1.00 [1.00, 1.00] | 0.1 | 0.4 | not separated" in text and "Runs left out: none." in text
    assert "(the verdict as stated): no: 0 of 4 rows hold." in text
    _five_seeds(quick, ("ga", "ppo"))
    assert campaign_verdict.main([str(quick), "--claim", "ga > ppo", "--claim", "ppo > ga"]) == 0
    assert _verdicts(quick) == [("ga > ppo", FINAL, "holds"), ("ga > ppo", ROBUST_FITNESS, "holds"),
                                ("ppo > ga", FINAL, "separated the other way"),
                                ("ppo > ga", ROBUST_FITNESS, "separated the other way")]
    assert "| 1.00 [1.00, 1.00] | 0.00794 | 0.0317 | holds |" in (quick / "verdict.md").read_text()  # 4 x 2/252


def test_medians_the_claimed_way_without_every_run_above_are_not_separated(tmp_path):
    copy = tmp_path / "quick-robust"
    shutil.copytree(ROBUST, copy)
    assert campaign_verdict.main([str(copy), "--claim", "cma > ppo"]) == 0
    verdicts = _verdicts(copy)
    assert [v[:2] for v in verdicts] == [("cma > ppo", FINAL), ("cma > ppo", ROBUST_FITNESS)]
    assert all(v[2].startswith("not separated") for v in verdicts)
    assert "lean" not in (copy / "verdict.md").read_text()


def test_runs_without_a_measure_or_unfinished_are_named_and_the_stated_claims_wait_for_their_runs(quick):
    final = quick / "ga-seed1" / "final.json"
    doc = json.loads(final.read_text())
    del doc["robust_fitness"]
    final.write_text(json.dumps(doc))
    (quick / "ppo-seed2" / "result.json").unlink()  # as if still running
    assert campaign_verdict.main([str(quick), "--claim", "ga > ppo"]) == 0
    assert _verdicts(quick) == [("ga > ppo", FINAL, "not separated (3 and 2 runs: p >= 0.2; the smallest of 2 rows "
                                                    "needs 0.025)"),
                                ("ga > ppo", ROBUST_FITNESS, "not separated (2 and 2 runs: p >= 0.33; the smallest "
                                                             "of 2 rows needs 0.025)")]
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


def test_the_fairness_rule_states_the_claims_the_script_judges_by_default():
    readme = (ROOT / "docs" / "fairness.md").read_text()
    stated = readme[readme.index("**The verdict, stated before the baselines' runs**"):]
    stated = stated[stated.index("The claims are"):stated.index(", each on the final fitness")]
    claims = re.findall(r"`([^`]+)`", stated)
    assert tuple(claims) == campaign_verdict.PAPER_BUDGET_CLAIMS


def test_the_readme_quotes_the_paper_budget_verdict_as_verdict_md_has_it():
    """The campaign's verdict paragraph and the results in brief (README, the site's home) give
    verdict.md's ratios, its p and Holm-adjusted p, and say no more than its verdicts do."""
    rows = [[c.strip() for c in line.strip().strip("|").split("|")]
            for line in (ROOT / "experiments/paper-budget/verdict.md").read_text().splitlines()
            if line.startswith("| ") and not line.startswith("| claim")]
    campaign = (ROOT / "experiments/paper-budget/README.md").read_text()
    paragraph = campaign[campaign.index("**The verdict** (`experiments/paper-budget/verdict.md`"):]
    paragraph = paragraph[:paragraph.index("**What we see.**")]
    briefs = []
    for page in (ROOT / "README.md", ROOT / "docs" / "index.md"):  # the front door and the site's home
        text = page.read_text()
        brief = text[text.index("- **GA against CMA-ES and PPO at the paper budget**"):]
        briefs.append(brief[:brief.index("\n- **", 1)])
    for text in (paragraph, *briefs):
        text = " ".join(text.split())
        for c in rows:
            assert f"{c[4]}x" in text, c[4]
        (p,), (adjusted,) = {c[6] for c in rows}, {c[7] for c in rows}
        assert f"p = {p}" in text and f"{adjusted} after Holm" in text
        if not any(c[8].startswith("holds") for c in rows):
            assert re.search(r"not separated|no row is separated", text) and "holds" not in text


def test_the_sample_efficiency_claims_are_judged_by_name_and_name_their_origin(quick, capsys):
    """``--claims sample-efficiency`` judges the claims its README states (six rows; the folder's
    missing ``ga:integral`` and ``sac`` runs give rows not judged), and refuses mixing with --claim."""
    assert campaign_verdict.main([str(quick), "--claims", "sample-efficiency"]) == 0
    text = (quick / "verdict.md").read_text()
    assert text.startswith("The claims stated before the sample-efficiency campaign's runs")
    assert [(c, m) for c, m, _ in _verdicts(quick)] == [
        (c, m) for c in campaign_verdict.SAMPLE_EFFICIENCY_CLAIMS for m in (FINAL, ROBUST_FITNESS)]
    assert "not yet: 6 of 6 rows not judged" in text
    with pytest.raises(SystemExit):
        campaign_verdict.main([str(quick), "--claims", "sample-efficiency", "--claim", "ga > ppo"])
    assert "give either --claim or --claims, not both" in capsys.readouterr().err
    readme = (ROOT / "experiments/sample-efficiency/README.md").read_text()
    stated = readme[readme.index("## The verdict, stated before any run"):]
    stated = stated[:stated.index("\n## ", 1)]
    assert tuple(re.findall(r"^\d\. `([^`]+)`", stated, re.M)) == campaign_verdict.SAMPLE_EFFICIENCY_CLAIMS


def test_six_clean_rows_of_five_runs_all_hold_and_eight_cannot():
    """Why the sample-efficiency family has three claims (two measures each): with 5 runs
    against 5, six clean separations all hold after Holm (6 x 0.0079 <= 0.05), eight cannot."""
    from paper_claims import between, judge

    above, below = [2.0, 2.1, 2.2, 2.3, 2.4], [1.0, 1.1, 1.2, 1.3, 1.4]
    for rows, holds in ((6, True), (8, False)):
        found = judge([between(f"a{i} > b{i}", "fitness", ("a", above), ("b", below), higher=True)
                       for i in range(rows)])
        assert all(f.verdict.startswith("holds") == holds for f in found), [f.verdict for f in found]
