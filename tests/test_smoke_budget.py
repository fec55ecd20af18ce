"""The documented smoke budget: `humanoid-crawl run ga --budget smoke` and `compare ga cma ppo
--budget smoke` succeed (each built-in optimiser with its SMOKE_OPTIONS).

Two tests, so that the run and the comparison can go to different test workers."""

import json

import pytest

from test_cli import cli


@pytest.mark.slow
def test_the_smoke_budget_runs_ga_with_its_smoke_options(tmp_path):
    """The documented smoke budget runs the GA with its SMOKE_OPTIONS, and says so."""
    out = cli("run", "ga", "--budget", "smoke", "--out", str(tmp_path / "ga"), "--no-progress")
    assert out.returncode == 0, out.stderr
    assert "smoke budget (120 sim s): ga runs with its SMOKE_OPTIONS" in out.stderr
    assert json.loads((tmp_path / "ga" / "run.json").read_text())["smoke_options"]["population_size"] == 4


@pytest.mark.slow
def test_the_smoke_budget_compares_the_default_optimizers(tmp_path):
    """`compare ga cma ppo --budget smoke` finishes a run of each and its report. (One seed: the
    statistics over seeds are the report tests'; each smoke run of PPO costs 20 s here.)"""
    out = cli("compare", "ga", "cma", "ppo", "--budget", "smoke", "--seeds", "1", "--out", str(tmp_path / "cmp"),
              "--no-progress")
    assert out.returncode == 0, out.stderr
    for name in ("| ga | 1 (0) |", "| cma | 1 (0) |", "| ppo | 1 (0) |"):
        assert name in out.stdout
    assert (tmp_path / "cmp" / "report.html").stat().st_size > 0
