"""Two runs at once (`compare --concurrent-runs 2`) against one after another, for SAC and PPO
at their campaign settings: the throughput of the core a one-core run leaves idle, and whether
every run's files are the same either way. Training nothing that is kept (temporary folders).

    .venv/bin/python experiments/concurrent-runs/two_at_once.py 300            # sim s a run; sac and ppo
    .venv/bin/python experiments/concurrent-runs/two_at_once.py 300 sac        # one of them

(PPO's first generation needs about 293 sim s: a smaller budget is refused.)

Run it on an otherwise idle machine (a campaign running beside it changes the times). SAC runs
with rl-zoo3's settings (the plugin's defaults) but ``learning_starts=100``, so that a short
run is mostly updates, as a campaign's runs are; PPO with its defaults.
"""
import json, subprocess, sys, tempfile, time
from pathlib import Path

OPTIONS = {"sac": ["--option", "sac.learning_starts=100"], "ppo": []}


def compare(entry: str, budget: float, out: Path, at_once: int) -> float:
    """Wall seconds of `compare ENTRY --seeds 2` at ``budget``, ``at_once`` runs at a time."""
    cmd = [sys.executable, "-m", "optimizers.common.cli", "compare", entry, "--seeds", "2", "--budget", f"{budget:g}",
           "--suite-episodes", "1", "--no-progress", "--concurrent-runs", str(at_once), "--out", str(out),
           *OPTIONS[entry]]
    start = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def run_walls(out: Path) -> list[float]:
    """Each run's own wall seconds (its result.json): the training alone, without the final
    evaluation and the report around it."""
    return [json.loads((run / "result.json").read_text())["wall_seconds"] for run in sorted(out.glob("*-seed*"))]


def same_files(a: Path, b: Path) -> bool:
    """Every run's best.json and final.json equal, and its curve but for the wall clock."""
    for run in sorted(p.name for p in a.glob("*-seed*")):
        for name in ("best.json", "final.json"):
            if (a / run / name).read_text() != (b / run / name).read_text():
                return False
        curves = [[{k: v for k, v in json.loads(line).items() if k != "wall_seconds"}
                   for line in (d / run / "curve.jsonl").read_text().splitlines()] for d in (a, b)]
        if curves[0] != curves[1]:
            return False
    return True


if __name__ == "__main__":
    budget = float(sys.argv[1])
    for entry in sys.argv[2:] or ("sac", "ppo"):
        with tempfile.TemporaryDirectory() as tmp:
            one = compare(entry, budget, Path(tmp) / "one", 1)
            two = compare(entry, budget, Path(tmp) / "two", 2)
            trained_one, trained_two = sum(run_walls(Path(tmp) / "one")), max(run_walls(Path(tmp) / "two"))
            print(f"{entry}: two runs of {budget:g} sim s, the training one after another {trained_one:.1f} s, two "
                  f"at once {trained_two:.1f} s (throughput {trained_one / trained_two:.3f}); the whole compare, final "
                  f"evaluations and report included, {one:.1f} s against {two:.1f} s ({one / two:.3f}); every run's "
                  f"files the same: {same_files(Path(tmp) / 'one', Path(tmp) / 'two')}", flush=True)
