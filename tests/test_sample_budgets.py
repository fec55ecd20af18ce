"""Who leads at which sample budget (optimizers/common/reporting/sample_budgets.py, ``humanoid-crawl
plot --table``), on tiny real runs of a black-box method and of SAC: each method's median best so
far at chosen simulated seconds, read from the runs' curve.jsonl, its leader, and the curve plot
on a log axis."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from optimizers import Budget, Problem
from optimizers.common.reporting.sample_budgets import best_so_far_at, default_budgets, leaders_markdown
from optimizers.common.running.runner import run
from optimizers.sac import SACTrainer

TINY = Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5})
ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> list[Path]:
    """Two seeds each of random search (16 sim s) and SAC (24 sim s, its smoke options, three
    evaluations): real runs, a few seconds each."""
    out = tmp_path_factory.mktemp("runs")
    dirs = []
    for seed in (0, 1):
        dirs.append(out / f"random_search-seed{seed}")
        run("random_search", TINY, Budget(16.0), seed=seed, run_dir=dirs[-1], options={"batch_size": 4},
            evaluator="serial")
        dirs.append(out / f"sac-seed{seed}")
        run("sac", TINY, Budget(24.0), seed=seed, run_dir=dirs[-1],
            options={**SACTrainer.SMOKE_OPTIONS, "learning_starts": 60, "n_evaluations": 3}, evaluator="serial")
    return dirs


def _by_hand(run_dir: Path, s: float) -> float:
    points = [json.loads(line) for line in (run_dir / "curve.jsonl").read_text().splitlines()]
    seen = [p["best"] for p in points if p["sim_seconds"] <= s]
    return max(seen) if seen else math.nan


def test_the_table_gives_each_methods_median_best_so_far_and_the_leader(runs):
    at = [1.0, 8.0, 16.0, 24.0]
    text = leaders_markdown(runs, at)
    rows = [[c.strip() for c in line.strip().strip("|").split("|")] for line in text.splitlines()
            if line.startswith("| ") and not line.startswith("| simulated")]
    assert [r[0] for r in rows] == ["1", "8", "16", "24"]
    header = next(line for line in text.splitlines() if line.startswith("| simulated"))
    assert header == "| simulated s | `random_search` | `sac` | leader |"
    for row, s in zip(rows, at):
        medians = {}
        for col, label in ((1, "random_search"), (2, "sac")):
            values = [v for v in (_by_hand(d, s) for d in runs if d.name.startswith(label)) if math.isfinite(v)]
            # random search's runs end at their 16 s budget: none past it; before a first point, none
            if label == "random_search" and s > 16.0:
                values = []
            if values:
                medians[label] = float(np.median(values))
                assert row[col].startswith(f"{medians[label]:.3g} [") and row[col].endswith(f"({len(values)})")
            else:
                assert row[col] == "- (0)"
        assert row[3] == ("-" if not medians else f"`{max(medians, key=medians.get)}`")
    assert rows[0][1:] == ["- (0)", "- (0)", "-"]  # no run has a point after 1 simulated s


def test_a_run_keeps_its_last_best_up_to_its_budget_and_has_none_past_it(runs):
    sac = next(d for d in runs if d.name == "sac-seed0")
    last = json.loads((sac / "curve.jsonl").read_text().splitlines()[-1])
    assert last["sim_seconds"] <= 24.0
    values = best_so_far_at(sac, [last["sim_seconds"], 24.0, 24.5])
    assert values[0] == values[1] == _by_hand(sac, 24.0) and math.isnan(values[2])
    assert default_budgets(runs) == pytest.approx([3.0, 6.0, 12.0, 18.0, 24.0])  # of the largest budget, SAC's


def test_plot_writes_the_log_axis_curves_and_the_table_and_refuses_at_without_table(runs, tmp_path):
    cmd = [sys.executable, "-m", "optimizers.common.cli", "plot", *map(str, runs), "--out", str(tmp_path / "c.png"),
           "--log-x", "--table", str(tmp_path / "c.md"), "--at", "8", "24"]
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "c.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "c.md").read_text() == leaders_markdown(runs, [8.0, 24.0])
    bad = subprocess.run(cmd[:-5] + ["--at", "8"], capture_output=True, text=True, cwd=ROOT)
    assert bad.returncode != 0
    assert bad.stderr.strip().splitlines() == [
        "humanoid-crawl: error: --at gives the budgets of --table's table; give --table MD too"]
    with pytest.raises(ValueError, match="sample budgets must be one or more positive numbers"):
        leaders_markdown(runs, [0.0])
