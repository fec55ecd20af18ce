#!/usr/bin/env bash
# Issue 16's campaigns in their order, each step resumable: run it again and it goes on where it
# stopped (a step that exited cleanly is skipped, a finished run reused, an unfinished one resumed
# from its checkpoint, a failed or refused one tried again). From the repository's root, on an
# otherwise idle machine (never beside a benchmark):
#
#     bash experiments/evidence_at_scale.sh                     # on this machine
#     bash experiments/evidence_at_scale.sh --trust-checkpoint  # on another (see experiments/README.md)
#
# Stop it with SIGTERM or Ctrl-C: the run being made writes its checkpoint first.
#   1. the tuning sweeps of the fairness rule (README, "Tuning"): about 1 h each for the GA and
#      CMA-ES, about 2.5 h for PPO;
#   2. experiments/tuned.toml: the settings they chose (python -m optimizers.common.running.sweep);
#   3. GA vs CMA-ES vs PPO at the paper budget with them: about 13 h; then its verdict.md, the
#      claims stated before the baselines' runs judged by their rule (examples/campaign_verdict.py);
#   4. the paper's Fig. 4 and Fig. 7 at the paper's scale (100 x 100, 3 runs a variant): about 13 h.
# (Estimates made on the 2-core machines of 2026-12-15 to 12-19 from docs/benchmarks.md's rates; each
# campaign's README, experiments/<campaign>/README.md, records what it took.)
#
# A step that exits cleanly leaves DIR/.step-done. A sweep with a failed or refused run stops the
# campaign: its choice decides every later step, so fix the cause and rerun (the sweep tries that
# run again), or accept the choice as it stands (its sweep.md lists the failed runs) with
# `touch DIR/.step-done`. A comparison with a failed run says so and the campaign goes on;
# rerunning the script tries that comparison's failed runs again.
set -uo pipefail
cd "$(dirname "$0")/.."
# CMA-ES's linear algebra goes through OpenBLAS, whose kernels (and roundings) differ between CPUs:
# an AVX-512 Intel machine and an AVX2 AMD one give CMA-ES runs that part in the last digits. The
# campaign spans sessions on whatever machine each gets, so it pins OpenBLAS's AVX2 ("Haswell")
# kernels wherever they run; with them an AVX-512 machine gives the AVX2 machines' CMA-ES results
# (tests/test_recorded_results.py's, checked 2026-12-15). PPO's PyTorch kernels have no such pin:
# see experiments/README.md. The GA's results are the same on every CPU seen so far either way.
if [ "$(uname -m)" = x86_64 ] && grep -qw avx2 /proc/cpuinfo 2>/dev/null; then
    export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell}
fi
HC=(.venv/bin/python -m optimizers.common.cli)
PY=.venv/bin/python
EXTRA=("$@")

CAMPAIGN=evidence_at_scale
source experiments/campaign_steps.sh  # step stop|go DIR COMMAND...

step stop experiments/sweep-ga "${HC[@]}" sweep ga:integral --grid 'weight_sigma=[0.2,0.1,0.4]' --budget quick \
    --seeds 2 --out experiments/sweep-ga --no-progress ${EXTRA[@]+"${EXTRA[@]}"}
step stop experiments/sweep-cma "${HC[@]}" sweep cma --grid 'sigma0=[0.3,0.15,0.6]' --budget quick \
    --seeds 2 --out experiments/sweep-cma --no-progress ${EXTRA[@]+"${EXTRA[@]}"}
step stop experiments/sweep-ppo "${HC[@]}" sweep ppo --grid 'learning_rate=[2.5e-4,1.25e-4,5e-4]' --budget quick \
    --seeds 2 --out experiments/sweep-ppo --no-progress ${EXTRA[@]+"${EXTRA[@]}"}

# The sweeps' choices, written anew each time (it is instant) and only whole: a sweep that chose
# nothing stops the campaign here, with its reason.
"$PY" -m optimizers.common.running.sweep experiments/sweep-ga/sweep.json experiments/sweep-cma/sweep.json \
    experiments/sweep-ppo/sweep.json > experiments/tuned.toml.tmp || exit 1
mv experiments/tuned.toml.tmp experiments/tuned.toml

step go experiments/paper-budget "${HC[@]}" compare ga:integral cma ppo --budget paper --seeds 3 \
    --config experiments/tuned.toml --out experiments/paper-budget --no-progress ${EXTRA[@]+"${EXTRA[@]}"}
# Written anew each time from the runs' final.json (instant); a run left out is named in it.
"$PY" examples/campaign_verdict.py experiments/paper-budget || exit 1

mkdir -p experiments/paper-figures
step go experiments/paper-figures "$PY" examples/paper_figures.py --scale paper --out experiments/paper-figures \
    --no-progress ${EXTRA[@]+"${EXTRA[@]}"}
