#!/usr/bin/env bash
# What the body changes (issue 49, item 4; experiments/four-bodies/README.md states the questions,
# the rule and the human-likeness criterion, fixed before any run): ga:integral at the quick
# budget, seeds 0 to 2, on four bodies of the MuJoCo twin at 960 Hz, then a strip of each best
# gait and the measures (analyse.py -> bodies.md, bodies.json). Each step is resumable: run it
# again and it goes on where it stopped. From the repository's root, on an otherwise idle machine:
#
#     bash experiments/four-bodies/run.sh                     # on this machine
#     bash experiments/four-bodies/run.sh --trust-checkpoint  # on another (see experiments/README.md)
#
# Arguments go to every compare (flags win). A dry run of the whole pipeline at a toy size into
# another folder (not the campaign):
#     OUT=/tmp/fb bash experiments/four-bodies/run.sh --budget 480 --seeds 1 --episode-seconds 4 \
#         --option ga:integral.population_size=4 --option ga:integral.survivors=2 \
#         --option ga:integral.offspring_per_survivor=1
set -uo pipefail
cd "$(dirname "$0")/../.."
PY=${PYTHON:-.venv/bin/python}
HC=("$PY" -m optimizers.common.cli)
FB=${OUT:-experiments/four-bodies}
EXTRA=("$@")

CAMPAIGN=four-bodies
source experiments/campaign_steps.sh  # step stop|go DIR COMMAND...

# Every body: the MuJoCo twin (the muscles exist only there), physics at 960 Hz (human strengths
# diverge under bang-bang actions at 240 Hz: docs/environment.md), everything else the paper's.
WORLD=(--env-kw engine=mujoco --env-kw physics_hz=960)
declare -A BODY=(
    [paper]=""
    [human]="--env-kw joint_strength=human"
    [human-springs]="--env-kw joint_strength=human --env-kw joint_springs=human"
    [muscles]="--env-kw joint_strength=human --env-kw actuation=muscle --env-kw muscle_forces=joint_strength --env-kw muscle_fibres=myoleg"
)
for body in paper human human-springs muscles; do
    # shellcheck disable=SC2086  # BODY's words are separate arguments
    step go $FB/$body "${HC[@]}" compare ga:integral --budget quick --seeds 3 "${WORLD[@]}" ${BODY[$body]} \
        --out $FB/$body --no-progress ${EXTRA[@]+"${EXTRA[@]}"}
done

# A strip of each best gait (six frames, start to end), then the measures; both written anew each time.
for best in $FB/*/ga-integral-seed*/best.json; do
    run=$(dirname "$best")
    "${HC[@]}" replay "$best" --strip "$run/strip.png" || echo "$CAMPAIGN: no strip of $run" >&2
done
"$PY" experiments/four-bodies/analyse.py $FB || exit 1
