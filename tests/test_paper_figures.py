"""examples/paper_figures.py end to end at its tiny test scale (a few seconds of physics)."""

from __future__ import annotations

import json

import pytest

import paper_figures  # examples/ is on sys.path (conftest.py)


def test_tiny_scale_draws_both_figures_and_the_table(tmp_path):
    out = tmp_path / "figures"
    assert paper_figures.main(["--scale", "tiny", "--out", str(out), "--no-progress"]) == 0

    assert (out / "fig4.png").stat().st_size > 0
    assert (out / "fig7.png").stat().st_size > 0
    table = (out / "paper_table.md").read_text()
    rows = [line for line in table.splitlines() if line.startswith("| ") and not line.startswith("| preset")]
    assert [row.split("|")[1].strip() for row in rows] == list(paper_figures.FIG7_PRESETS)

    # every run used exactly the budget its generations need: 5 + 1 x 4 trials of 2 s
    runs = out / "runs-tiny"
    for folder in [runs / "fig4" / "ga-distance-seed0"] + [runs / "fig7" / f"ga-{p}-seed0"
                                                           for p in paper_figures.FIG7_PRESETS]:
        result = json.loads((folder / "result.json").read_text())
        assert result["status"] == "done" and result["generations"] == 2
        assert result["sim_seconds_used"] == pytest.approx(18.0)
        spec = json.loads((folder / "run.json").read_text())
        assert spec["problem"]["fitness"] == paper_figures.PRESET_FITNESS[spec["preset"]]

    # a rerun reuses the finished runs
    assert paper_figures.main(["--scale", "tiny", "--out", str(out), "--no-progress"]) == 0


def test_small_scale_budget_and_annealing_span_the_run():
    small = paper_figures.SCALES["small"]
    assert small.population == 20 and small.generations == 15 and small.seeds == 3
    assert small.budget_().sim_seconds == (20 + 14 * 16) * 20.0
    decay = small.options()["temperature_decay"]
    assert 2.0 * decay ** (small.generations - 1) == pytest.approx(0.27)
    paper = paper_figures.SCALES["paper"]
    assert "temperature_decay" not in paper.options() and paper.budget_().sim_seconds == 200_000
    assert paper.sim_seconds_per_run() == 160_400
