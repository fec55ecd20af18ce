"""Two PPO runs at once against one alone, in the old settings and today's: the throughput of
using the core a run's gradient steps leave idle, and whether seed 0's best is the same.

    .venv/bin/python experiments/ppo-speed/two_runs_at_once.py 600     # sim s a run
"""
import json, subprocess, sys, tempfile, time
from pathlib import Path

def go(n, tmp, budget, options):
    cmd = [sys.executable, "-m", "optimizers.common.cli", "run", "ppo", "--budget", str(budget), "--no-progress",
           "--option", "n_evaluations=1"] + [x for o in options for x in ("--option", o)]
    t = time.perf_counter()
    procs = [subprocess.Popen(cmd + ["--seed", str(k), "--out", f"{tmp}/{n}-{k}"], stdout=subprocess.DEVNULL)
             for k in range(n)]
    for p in procs:
        assert p.wait() == 0
    return time.perf_counter() - t

if __name__ == "__main__":
    budget = float(sys.argv[1])
    for label, options in (("old defaults (2 envs, Adam loop)", ["n_envs=2", "fused_adam=false"]),
                           ("now (8 envs, fused Adam)", [])):
        with tempfile.TemporaryDirectory() as tmp:
            one = go(1, tmp, budget, options)
            two = go(2, tmp, budget, options)
            a = Path(f"{tmp}/1-0/best.json").read_text()
            b = Path(f"{tmp}/2-0/best.json").read_text()
            print(f"{label}: one run alone {one:.1f} s ({budget / one:.2f} sim s/s); two at once {two:.1f} s "
                  f"({2 * budget / two:.2f} sim s/s in all); throughput two / one {2 * one / two:.3f}; "
                  f"seed 0 the same either way: {a == b}", flush=True)
