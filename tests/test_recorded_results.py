"""Recorded results (nevergrad's ``recorded_recommendations.csv``): every built-in optimiser's
best fitness, distance and energy under its ``SMOKE_OPTIONS``, a fixed seed and a tiny
problem, pinned in ``tests/recorded_results.json``. Any change to an optimiser's random draws,
its defaults or the physics changes these numbers and fails here, on purpose: if the change
is meant, regenerate the file and say so in the commit::

    .venv/bin/python tests/test_recorded_results.py      # rewrites tests/recorded_results.json
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import pytest

RECORD = Path(__file__).resolve().parent / "recorded_results.json"
ENTRIES = ("ga", "ga:integral", "ga:sensory", "cma", "ppo", "ppo fused_adam=false")
"""Registry entries, and one with an option on top (``ENTRY KEY=VALUE``): PPO with SB3's own
Adam loop, whose numbers are PPO's from before ``fused_adam``."""
SEED = 5
BUDGET_SIM_SECONDS = 60.0


def _result(entry: str, run_dir: Path) -> dict[str, float]:
    from optimizers import Budget, Problem, registry, run
    from optimizers.common.runner import parse_entry

    entry, *extra = entry.split(" ")
    name, _ = parse_entry(entry)
    options = dict(registry.get(name).SMOKE_OPTIONS)
    for key, value in (option.split("=") for option in extra):
        options[key] = json.loads(value)
    problem = Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5})
    result = run(entry, problem, Budget(BUDGET_SIM_SECONDS), seed=SEED, run_dir=run_dir,
                 options=options, evaluator="serial")
    return {k: result.best[k] for k in ("fitness", "distance", "energy")} | {"sim_seconds_used": result.sim_seconds_used}


@pytest.mark.parametrize("entry", ENTRIES)
def test_recorded_result(entry, tmp_path):
    recorded = json.loads(RECORD.read_text())["results"]
    assert _result(entry, tmp_path / "run") == recorded[entry], (
        f"{entry}'s result changed; if that is meant, regenerate {RECORD.name} (see this module's docstring)")


if __name__ == "__main__":
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for entry in ENTRIES:
            results[entry] = _result(entry, Path(tmp) / entry.replace(":", "-"))
            print(entry, results[entry], file=sys.stderr)
    doc = {"command": ".venv/bin/python tests/test_recorded_results.py",
           "problem": "2 s trials, start point at 0.5 s, efficiency fitness", "seed": SEED,
           "budget_sim_seconds": BUDGET_SIM_SECONDS, "options": "each optimiser's SMOKE_OPTIONS",
           "results": results}
    RECORD.write_text(json.dumps(doc, indent=2) + "\n")
    print(f"wrote {RECORD}", file=sys.stderr)
