"""Recorded results (nevergrad's ``recorded_recommendations.csv``): every built-in optimiser's
best fitness, distance and energy under its ``SMOKE_OPTIONS``, a fixed seed and a tiny
problem, pinned in ``tests/recorded_results.json``. Any change to an optimiser's random draws,
its defaults or the physics changes these numbers and fails here, on purpose: if the change
is meant, regenerate the file and say so in the commit::

    .venv/bin/python tests/test_recorded_results.py      # rewrites this CPU class's results

The numbers are kept **per CPU class** (``optimizers.common.provenance.cpu_class``: the CPU's
vendor and the vector instructions PyTorch uses). The GA's results are the same on every class seen so far; CMA-ES's
go through OpenBLAS's linear algebra and PPO's through PyTorch's kernels, whose code paths, and
so whose roundings, differ between CPUs, and a rollout amplifies the last bit into another
trajectory. So an entry is checked against its class's record, and, on a class with no record,
only where every recorded class agrees (the GA); the others are skipped there, with the command
that records the class. Regenerating writes the current class and keeps the others: after a
meant change, regenerate on every class (or delete the classes you cannot run).
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import pytest

from optimizers.common.provenance import cpu_class

RECORD = Path(__file__).resolve().parent / "recorded_results.json"
ENTRIES = ("ga", "ga:integral", "ga:sensory", "cma", "ppo", "ppo fused_adam=false")
"""Registry entries, and one with an option on top (``ENTRY KEY=VALUE``): PPO with SB3's own
Adam loop, whose numbers are PPO's from before ``fused_adam``."""
SEED = 5
BUDGET_SIM_SECONDS = 60.0


def recorded(entry: str) -> dict | None:
    """The result to expect for ``entry`` here: this CPU class's record, else the one every
    recorded class agrees on, else None (nothing to compare with on this class)."""
    by_class = json.loads(RECORD.read_text())["results"]
    mine = by_class.get(cpu_class())
    if mine is not None:
        return mine[entry]
    values = [results[entry] for results in by_class.values()]
    return values[0] if all(v == values[0] for v in values) else None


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
    expected = recorded(entry)
    if expected is None:
        pytest.skip(f"{entry}'s result depends on the CPU and none is recorded for this one ({cpu_class()}); "
                    f"`.venv/bin/python tests/test_recorded_results.py` records it")
    assert _result(entry, tmp_path / "run") == expected, (
        f"{entry}'s result changed on {cpu_class()}; if that is meant, regenerate {RECORD.name} "
        "(see this module's docstring)")


def test_the_cpu_class_names_the_vector_instructions_pytorch_uses():
    """``cpu_class`` reads /proc/cpuinfo without importing torch; it must name what torch picks."""
    import platform

    torch = pytest.importorskip("torch")
    if platform.system() != "Linux" or platform.machine() != "x86_64":
        pytest.skip("cpu_class reads the ISA from /proc/cpuinfo's flags on x86_64 Linux only")
    assert cpu_class().split()[-1] == torch.backends.cpu.get_cpu_capability()


def test_the_ga_gives_the_same_results_on_every_recorded_cpu_class():
    """What the docstring says of the GA, checked on the record (every class holds every entry)."""
    by_class = json.loads(RECORD.read_text())["results"]
    assert all(set(results) == set(ENTRIES) for results in by_class.values())
    for entry in ("ga", "ga:integral", "ga:sensory"):
        assert len({json.dumps(results[entry]) for results in by_class.values()}) == 1, entry


if __name__ == "__main__":
    doc = json.loads(RECORD.read_text()) if RECORD.exists() else {"results": {}}
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for entry in ENTRIES:
            results[entry] = _result(entry, Path(tmp) / entry.replace(":", "-"))
            print(entry, results[entry], file=sys.stderr)
    doc.update({"command": ".venv/bin/python tests/test_recorded_results.py",
                "problem": "2 s trials, start point at 0.5 s, efficiency fitness", "seed": SEED,
                "budget_sim_seconds": BUDGET_SIM_SECONDS, "options": "each optimiser's SMOKE_OPTIONS",
                "results_are": "per CPU class (optimizers.common.provenance.cpu_class)"})
    doc["results"] = {**doc["results"], cpu_class(): results}
    RECORD.write_text(json.dumps(doc, indent=2) + "\n")
    print(f"wrote {cpu_class()}'s results to {RECORD}", file=sys.stderr)
