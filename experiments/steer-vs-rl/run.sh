#!/usr/bin/env bash
# The GA's gait library with the steering controller against PPO trained on HumanoidCrawlNavigate-v0
# (issue 48, item 5; experiments/steer-vs-rl/README.md states the questions and the verdict rule,
# fixed before any run): three libraries (seeds 0 to 2, 60,000 sim s a gait, four gaits), three PPO
# runs (seeds 0 to 2, 240,000 sim s each: the libraries' evolution allowance), each scored on the
# held-out course suite in PyBullet and MuJoCo (humanoid-crawl courses), then analyse.py ->
# verdict.md, verdict.json. Each step is resumable: run it again and it goes on where it stopped (a
# PPO run from its checkpoint; a library evolution, which keeps no checkpoint, from its start).
# From the repository's root, on an otherwise idle machine:
#
#     bash experiments/steer-vs-rl/run.sh                     # on this machine
#     bash experiments/steer-vs-rl/run.sh --trust-checkpoint  # on another (see experiments/README.md)
#
# SMOKE=1 OUT=/tmp/steer-vs-rl bash experiments/steer-vs-rl/run.sh   checks the script end to end at a
# tiny budget (one seed, the smoke library, 480 sim s of PPO, one course of 5 s; a few minutes),
# never into this folder.
set -uo pipefail
cd "$(dirname "$0")/../.."
PY=${PYTHON:-.venv/bin/python}
HC=("$PY" -m optimizers.common.cli)
D=${OUT:-experiments/steer-vs-rl}
EXTRA=("$@")

CAMPAIGN=steer-vs-rl
source experiments/campaign_steps.sh  # step stop|go DIR COMMAND...

GAIT_BUDGET=60000                # sim s a gait's evolution may spend (README.md: Budget)
PPO_BUDGET=$((4 * GAIT_BUDGET))  # the libraries' evolution allowance: 4 gaits
SEEDS=(0 1 2)
COURSES=(--engine both)          # every suite course, the env's 60 s limit
PPO_OPTIONS=()
if [ "${SMOKE:-0}" = 1 ]; then
    [ "$D" = experiments/steer-vs-rl ] && { echo "$CAMPAIGN: SMOKE=1 needs OUT=/tmp/..." >&2; exit 2; }
    GAIT_BUDGET=smoke PPO_BUDGET=480 SEEDS=(0) COURSES=(--engine both --courses 1 --seconds 5)
    PPO_OPTIONS=(--option n_envs=2 --option n_steps=32 --option batch_size=32 --option n_epochs=2
                 --option n_evaluations=2)
fi

for seed in "${SEEDS[@]}"; do
    # The GA's library: its integral preset on a 1 Hz base (the library's defaults), weight_sigma at
    # the first edition's tuned value (experiments/tuned.toml), every core.
    lib=$D/library-seed$seed
    mkdir -p "$lib"
    step go "$lib" "${HC[@]}" library evolve --out "$lib/library.json" --budget "$GAIT_BUDGET" --seed "$seed" \
        --option weight_sigma=0.4 --evaluator process
done
for seed in "${SEEDS[@]}"; do
    # PPO on the navigation env: 60 s episodes (the course limit), its best chosen by course_progress,
    # learning_rate at the first edition's tuned value (experiments/tuned.toml's [options."ppo"]).
    ppo=$D/ppo-seed$seed
    step go "$ppo" "${HC[@]}" run ppo --env HumanoidCrawlNavigate-v0 --fitness course_progress --episode-seconds 60 \
        --budget "$PPO_BUDGET" --seed "$seed" --config experiments/tuned.toml --out "$ppo" --no-progress \
        ${PPO_OPTIONS[@]+"${PPO_OPTIONS[@]}"} ${EXTRA[@]+"${EXTRA[@]}"}
done

# The held-out suite, both engines: courses.json (written at its end, atomically) marks a scored controller.
for seed in "${SEEDS[@]}"; do
    [ -f "$D/library-seed$seed/courses.json" ] || [ ! -f "$D/library-seed$seed/library.json" ] ||
        "${HC[@]}" courses "$D/library-seed$seed/library.json" "${COURSES[@]}" --out "$D/library-seed$seed/courses.json" ||
        echo "$CAMPAIGN: library seed $seed not scored" >&2
    [ -f "$D/ppo-seed$seed/courses.json" ] || [ ! -f "$D/ppo-seed$seed/result.json" ] ||
        "${HC[@]}" courses "$D/ppo-seed$seed" "${COURSES[@]}" --out "$D/ppo-seed$seed/courses.json" ||
        echo "$CAMPAIGN: ppo seed $seed not scored" >&2
done
"$PY" experiments/steer-vs-rl/analyse.py "$D" || exit 1
