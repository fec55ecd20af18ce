#!/usr/bin/env bash
# The sample-efficiency comparison (issue 47; experiments/sample-efficiency/README.md), in its
# order, each step resumable: run it again and it goes on where it stopped (a step that exited
# cleanly is skipped, a finished run reused, an unfinished one resumed from its checkpoint, a failed
# or refused one tried again). From the repository's root, on an otherwise idle machine:
#
#     bash experiments/sample-efficiency/run.sh                     # on this machine
#     bash experiments/sample-efficiency/run.sh --trust-checkpoint  # on another (see experiments/README.md)
#
# Stop it with SIGTERM or Ctrl-C: the run being made writes its checkpoint first.
#   1. the tuning sweeps of the rule (docs/fairness.md, optimizers/common/running/fairness.py,
#      CAMPAIGNS["sample-efficiency"]): two knobs a method, one at a time, each extended past a chosen
#      edge value to its bound; 2 seeds (100, 101) at the comparison's own budget, 12,000 simulated s.
#      A sweep with a failed or refused run stops the campaign (its choice decides the rest): fix the
#      cause and rerun, or accept its choice with `touch DIR/.step-done`;
#   2. tuned.toml: the settings they chose (python -m optimizers.common.running.sweep);
#   3. ga:integral vs cma vs ppo vs sac at 12,000 simulated s, 5 seeds (0 to 4), each final evaluation
#      with the robustness suite; then each best replayed in the MuJoCo twin (transfer);
#   4. verdict.md (examples/campaign_verdict.py --claims sample-efficiency: the claims the README
#      states, exact two-sided tests, Holm's correction over the six rows) and the curves
#      (humanoid-crawl plot: curves.png, not committed, and curves.md, who leads at which budget).
# Arguments go to every sweep and to the comparison (flags win over tuned.toml). A dry run of the
# whole pipeline at a toy size into another folder (not the campaign; about 15 minutes; README.md,
# "Dry run", says why this size):
#     OUT=/tmp/se bash experiments/sample-efficiency/run.sh --budget smoke --seeds 2 \
#         --episode-seconds 0.8 --env-kw start_time=0.2
# Every command is then the campaign's own, as written below, with --out and --config pointed into
# OUT (given after them: the last one wins); the toy size is the arguments' alone. Into the
# campaign's folder it takes only --trust-checkpoint, --workers, --evaluator and --ray-address.
set -uo pipefail
cd "$(dirname "$0")/../.."
if [ "$(uname -m)" = x86_64 ] && grep -qw avx2 /proc/cpuinfo 2>/dev/null; then
    export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell}  # CMA-ES's numbers on every AVX2/AVX-512 CPU: see evidence_at_scale.sh
fi
PY=${PYTHON:-.venv/bin/python}
HC=("$PY" -m optimizers.common.cli)
HERE=experiments/sample-efficiency
SE=${OUT:-$HERE}
SE=${SE%/}
EXTRA=("$@")

CAMPAIGN=sample-efficiency
source experiments/campaign_steps.sh  # step stop|go DIR COMMAND...

# The campaign's folder holds the rule's runs only: an argument that changes a run (a toy size)
# needs OUT; those that say where and how trials run, or trust a checkpoint, may go to either.
if [ "$SE" = "$HERE" ]; then
    set -- ${EXTRA[@]+"${EXTRA[@]}"}
    while [ $# -gt 0 ]; do
        case $1 in
            --trust-checkpoint|--workers=*|--evaluator=*|--ray-address=*) ;;
            --workers|--evaluator|--ray-address) shift ;;
            *) echo "$CAMPAIGN: $1 would change the rule's runs in $HERE (there: --trust-checkpoint, --workers," \
                    "--evaluator, --ray-address); a dry run at a toy size needs OUT=/tmp/..." >&2
               exit 2 ;;
        esac
        shift
    done
fi
# into DIR [TOML]: INTO, the arguments that point a command's --out (and --config) into OUT; none
# for the campaign itself, whose commands name its folder already.
into() {
    INTO=()
    [ "$SE" = "$HERE" ] || INTO=(--out "$1" ${2:+--config "$2"})
}
mkdir -p "$SE/sweep-ga" "$SE/sweep-cma" "$SE/sweep-ppo" "$SE/sweep-sac" "$SE/.steps/transfer" || exit 1

into "$SE/sweep-ga"
step stop "$SE/sweep-ga" "${HC[@]}" sweep ga:integral --grid 'weight_sigma=[0.2,0.1,0.4]' --grid 'parameter_change_probability=[0.2,0.1,0.4]' --extend 'weight_sigma=[0.025,1.6]' --extend 'parameter_change_probability=[0.025,0.8]' --coordinate --budget 12000 --seeds 2 --out experiments/sample-efficiency/sweep-ga \
    ${INTO[@]+"${INTO[@]}"} --no-progress ${EXTRA[@]+"${EXTRA[@]}"}
into "$SE/sweep-cma"
step stop "$SE/sweep-cma" "${HC[@]}" sweep cma --grid 'sigma0=[0.3,0.15,0.6]' --grid 'population_size=[18,9,36]' --extend 'sigma0=[0.01875,1.2]' --extend 'population_size=[4,144]' --coordinate --budget 12000 --seeds 2 --out experiments/sample-efficiency/sweep-cma \
    ${INTO[@]+"${INTO[@]}"} --no-progress ${EXTRA[@]+"${EXTRA[@]}"}
into "$SE/sweep-ppo"
step stop "$SE/sweep-ppo" "${HC[@]}" sweep ppo --grid 'learning_rate=[0.00025,0.000125,0.0005]' --grid 'reward_energy_weight=[0.0001,5e-05,0.0002]' --extend 'learning_rate=[1.5625e-05,0.002]' --extend 'reward_energy_weight=[1.25e-05,0.0064]' --coordinate --budget 12000 --seeds 2 --out experiments/sample-efficiency/sweep-ppo \
    ${INTO[@]+"${INTO[@]}"} --concurrent-runs 2 --no-progress ${EXTRA[@]+"${EXTRA[@]}"}
into "$SE/sweep-sac"
step stop "$SE/sweep-sac" "${HC[@]}" sweep sac --grid 'learning_rate=[0.0003,0.00015,0.0006]' --grid 'reward_energy_weight=[0.0001,5e-05,0.0002]' --extend 'learning_rate=[1.875e-05,0.0012]' --extend 'reward_energy_weight=[1.25e-05,0.0064]' --coordinate --budget 12000 --seeds 2 --out experiments/sample-efficiency/sweep-sac \
    ${INTO[@]+"${INTO[@]}"} --concurrent-runs 2 --no-progress ${EXTRA[@]+"${EXTRA[@]}"}

# The sweeps' choices, written anew each time (instant) and only whole.
"$PY" -m optimizers.common.running.sweep "$SE/sweep-ga/sweep.json" "$SE/sweep-cma/sweep.json" \
    "$SE/sweep-ppo/sweep.json" "$SE/sweep-sac/sweep.json" > "$SE/tuned.toml.tmp" || exit 1
mv "$SE/tuned.toml.tmp" "$SE/tuned.toml"

into "$SE" "$SE/tuned.toml"
step go "$SE" "${HC[@]}" compare ga:integral cma ppo sac --budget 12000 --seeds 5 --config experiments/sample-efficiency/tuned.toml --out experiments/sample-efficiency \
    ${INTO[@]+"${INTO[@]}"} --concurrent-runs 2 --no-progress ${EXTRA[@]+"${EXTRA[@]}"}
# The transfer only once every run is finished (the comparison's step done), so no best is missed.
if [ -f "$SE/.step-done" ]; then
    step go "$SE/.steps/transfer" "${HC[@]}" transfer "$SE" --engine mujoco
fi
# Written anew each time from the runs' files (instant); a run left out is named in verdict.md.
"$PY" examples/campaign_verdict.py "$SE" --claims sample-efficiency || exit 1
RUNS=()  # the finished runs only (result.json and no failed.txt): a run under way would pull its medians back
for run in "$SE"/*-seed*; do [ -f "$run/result.json" ] && [ ! -f "$run/failed.txt" ] && RUNS+=("$run"); done
if [ ${#RUNS[@]} -gt 0 ]; then
    "${HC[@]}" plot "${RUNS[@]}" --out "$SE/curves.png" --log-x --log-y --table "$SE/curves.md" || exit 1
fi
