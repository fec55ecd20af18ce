"""experiments/run_log.py: the run-log table of experiments/*/runs.md, from the committed files."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run_log():
    spec = importlib.util.spec_from_file_location("run_log", ROOT / "experiments" / "run_log.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_committed_paper_budget_run_is_logged_with_its_stretches_and_final():
    campaign = ROOT / "experiments" / "paper-budget"
    rows = _run_log().run_rows(campaign)
    runs = sorted(p.parent for p in campaign.rglob("sessions.jsonl"))
    assert len(rows) == len(runs) == 9
    for run in runs:
        (row,) = [r for r in rows if r.startswith(f"| `{run.name}` |")]
        sessions = [json.loads(s) for s in (run / "sessions.jsonl").read_text().splitlines()]
        assert row.count(" sim s, ") == len(sessions)
        assert all(session["commit"][:7] in row for session in sessions)
        final = json.loads((run / "final.json").read_text())
        assert f"| {final['fitness']:.4g} | {final['robust_fitness']:.4g} |" in row


def test_rows_follow_the_order_the_runs_began(tmp_path):
    starts = {"late": "2026-12-21T10:00:00+00:00", "early": "2026-12-20T10:00:00+00:00"}
    for name, started in starts.items():
        run = tmp_path / name
        run.mkdir()
        machine = {"cpu_class": "GenuineIntel AVX512"}
        session = {"started": started, "from_sim_seconds": 0.0, "commit": "0" * 40,
                   "machine": machine}
        (run / "sessions.jsonl").write_text(json.dumps(session) + "\n")
    rows = _run_log().run_rows(tmp_path)
    assert [row.split("`")[1] for row in rows] == ["early", "late"]
    assert all("under way" in row and "Intel AVX512" in row for row in rows)
