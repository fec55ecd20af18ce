#!/usr/bin/env bash
# Issue 16's campaigns in their order, each step resumable: run it again and it goes on where it
# stopped (a step that finished with no failed run is skipped, a finished run reused, an unfinished one resumed from its
# checkpoint). From the repository's root, on an otherwise idle machine (never beside a benchmark):
#
#     bash experiments/evidence_at_scale.sh                     # on this machine
#     bash experiments/evidence_at_scale.sh --trust-checkpoint  # on another (see experiments/README.md)
#
# Stop it with SIGTERM or Ctrl-C: the run being made writes its checkpoint first.
#   1. the tuning sweeps of the fairness rule (README, "Tuning"): about 1 h each for the GA and
#      CMA-ES, about 4 h for PPO;
#   2. experiments/tuned.toml: the settings they chose (python -m optimizers.common.sweep);
#   3. GA vs CMA-ES vs PPO at the paper budget with them: about 20 h;
#   4. the paper's Fig. 4 and Fig. 7 at the paper's scale (100 x 100, 3 runs a variant).
set -euo pipefail
cd "$(dirname "$0")/.."
HC=(.venv/bin/python -m optimizers.common.cli)
PY=.venv/bin/python
EXTRA=("$@")

done_in() {  # DIR FILE: the step wrote FILE (its last output) and none of its runs failed
    [ -f "$1/$2" ] && [ -z "$(find "$1" -name failed.txt -print -quit)" ]
}

sweep() {  # OUT ENTRY GRID
    if ! done_in "$1" sweep.json; then
        "${HC[@]}" sweep "$2" --grid "$3" --budget quick --seeds 2 --out "$1" --no-progress "${EXTRA[@]}"
    fi
}
sweep experiments/sweep-ga ga:integral 'weight_sigma=[0.2,0.1,0.4]'
sweep experiments/sweep-cma cma 'sigma0=[0.3,0.15,0.6]'
sweep experiments/sweep-ppo ppo 'learning_rate=[2.5e-4,1.25e-4,5e-4]'

if [ ! -f experiments/tuned.toml ]; then
    "$PY" -m optimizers.common.sweep experiments/sweep-ga/sweep.json experiments/sweep-cma/sweep.json \
        experiments/sweep-ppo/sweep.json > experiments/tuned.toml.tmp
    mv experiments/tuned.toml.tmp experiments/tuned.toml
fi

if ! done_in experiments/paper-budget summary.md; then
    "${HC[@]}" compare ga:integral cma ppo --budget paper --seeds 3 --config experiments/tuned.toml \
        --out experiments/paper-budget --no-progress "${EXTRA[@]}"
fi

if ! done_in experiments/paper-figures paper_table.md; then
    "$PY" examples/paper_figures.py --scale paper --out experiments/paper-figures --no-progress "${EXTRA[@]}"
fi
