#!/usr/bin/env bash
# The paper-budget verdict, second edition (issue 46; experiments/paper-budget-v2/README.md), in
# its order, each step resumable: run it again and it goes on where it stopped (a step that exited
# cleanly is skipped, a finished run reused, an unfinished one resumed from its checkpoint, a failed
# or refused one tried again). From the repository's root, on an otherwise idle machine:
#
#     bash experiments/paper-budget-v2/run.sh                     # on this machine
#     bash experiments/paper-budget-v2/run.sh --trust-checkpoint  # on another (see experiments/README.md)
#
# Stop it with SIGTERM or Ctrl-C: the run being made writes its checkpoint first.
#   1. the first edition's sweep runs copied in where today's code plans the very same runs
#      (reuse_runs.py: the first pass of each sweep is the first edition's grid);
#   2. the tuning sweeps of the rule (docs/fairness.md, optimizers/common/running/fairness.py): two knobs a
#      method, one at a time, each extended past a chosen edge value to its bound; 2 seeds (100, 101)
#      at the quick budget. A sweep with a failed or refused run stops the campaign (its choice decides
#      the rest): fix the cause and rerun, or accept its choice with `touch DIR/.step-done`;
#   3. tuned.toml: the settings they chose (python -m optimizers.common.running.sweep);
#   4. the first edition's runs of seeds 0 to 2 copied in where the tuned setting did not change;
#   5. GA vs CMA-ES vs PPO at the paper budget, 5 seeds (0 to 4);
#   6. every best replayed in the MuJoCo twin (transfer.md), once all 15 are finished;
#   7. verdict.md (examples/campaign_verdict.py: exact two-sided tests, Holm's correction over its rows).
set -uo pipefail
cd "$(dirname "$0")/../.."
if [ "$(uname -m)" = x86_64 ] && grep -qw avx2 /proc/cpuinfo 2>/dev/null; then
    export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell}  # CMA-ES's numbers on every AVX2/AVX-512 CPU: see evidence_at_scale.sh
fi
PY=${PYTHON:-.venv/bin/python}
HC=("$PY" -m optimizers.common.cli)
V2=experiments/paper-budget-v2
EXTRA=("$@")

CAMPAIGN=paper-budget-v2
source experiments/campaign_steps.sh  # step stop|go DIR COMMAND...

for method in ga cma ppo; do
    "$PY" $V2/reuse_runs.py sweep experiments/sweep-$method $V2/sweep-$method || exit 1
done

step stop $V2/sweep-ga "${HC[@]}" sweep ga:integral --grid 'weight_sigma=[0.2,0.1,0.4]' --grid 'parameter_change_probability=[0.2,0.1,0.4]' --extend 'weight_sigma=[0.025,1.6]' --extend 'parameter_change_probability=[0.025,0.8]' --coordinate --budget quick --seeds 2 --out experiments/paper-budget-v2/sweep-ga \
    --no-progress ${EXTRA[@]+"${EXTRA[@]}"}
step stop $V2/sweep-cma "${HC[@]}" sweep cma --grid 'sigma0=[0.3,0.15,0.6]' --grid 'population_size=[18,9,36]' --extend 'sigma0=[0.01875,1.2]' --extend 'population_size=[4,144]' --coordinate --budget quick --seeds 2 --out experiments/paper-budget-v2/sweep-cma \
    --no-progress ${EXTRA[@]+"${EXTRA[@]}"}
step stop $V2/sweep-ppo "${HC[@]}" sweep ppo --grid 'learning_rate=[0.00025,0.000125,0.0005]' --grid 'reward_energy_weight=[0.0001,5e-05,0.0002]' --extend 'learning_rate=[1.5625e-05,0.002]' --extend 'reward_energy_weight=[1.25e-05,0.0064]' --coordinate --budget quick --seeds 2 --out experiments/paper-budget-v2/sweep-ppo \
    --no-progress ${EXTRA[@]+"${EXTRA[@]}"}

# The sweeps' choices, written anew each time (instant) and only whole.
"$PY" -m optimizers.common.running.sweep $V2/sweep-ga/sweep.json $V2/sweep-cma/sweep.json $V2/sweep-ppo/sweep.json \
    > $V2/tuned.toml.tmp || exit 1
mv $V2/tuned.toml.tmp $V2/tuned.toml

"$PY" $V2/reuse_runs.py compare experiments/paper-budget $V2 $V2/tuned.toml ga:integral cma ppo --seeds 0 1 2 || exit 1
step go $V2 "${HC[@]}" compare ga:integral cma ppo --budget paper --seeds 5 --config experiments/paper-budget-v2/tuned.toml --out experiments/paper-budget-v2 \
    --concurrent-runs 2 --no-progress ${EXTRA[@]+"${EXTRA[@]}"}
# Every best replayed in the MuJoCo twin (transfer.md, each summary's MuJoCo column), once every
# run is finished and evaluated: issue 46 item 3, as experiments/paper-budget/transfer.md.
if [ -f "$V2/.step-done" ]; then
    mkdir -p "$V2/.steps/transfer-mujoco" && step go "$V2/.steps/transfer-mujoco" "${HC[@]}" transfer $V2 --engine mujoco
fi
# Written anew each time from the runs' final.json (instant); a run left out is named in it.
"$PY" examples/campaign_verdict.py $V2 || exit 1
