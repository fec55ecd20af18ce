#!/usr/bin/env bash
# The GA's gait library with the steering controller against PPO trained on HumanoidCrawlNavigate-v0
# (issue 48, item 5; experiments/steer-vs-rl/README.md states the questions and the verdict rule,
# fixed before any run): five libraries (seeds 0 to 4, 60,000 sim s a gait, four gaits), five PPO
# runs (seeds 0 to 4, 240,000 sim s each: the libraries' evolution allowance; one `compare`, two
# runs at a time), each scored on the held-out course suite in PyBullet and MuJoCo (humanoid-crawl
# courses) once it has finished, then analyse.py -> verdict.md, verdict.json, and a GIF of the best
# library following the suite's first course. Each step is resumable: run it again and it goes on
# where it stopped (a PPO run from its checkpoint, a library evolution from the generation its
# library.checkpoint.pkl kept). From the repository's root, on an otherwise idle machine:
#
#     bash experiments/steer-vs-rl/run.sh                     # on this machine
#     bash experiments/steer-vs-rl/run.sh --trust-checkpoint  # on another (see experiments/README.md)
#
# Stop it with SIGTERM to the compare (`kill -TERM <pid>`: both PPO runs checkpoint first) or to a
# library evolve (its checkpoint holds the last generation). SMOKE=1 OUT=/tmp/steer-vs-rl bash experiments/steer-vs-rl/run.sh
# checks the script end to end at a tiny budget (two seeds, the smoke library, 480 sim s of PPO, one
# course of 5 s; several minutes), never into this folder.
set -uo pipefail
cd "$(dirname "$0")/../.."
PY=${PYTHON:-.venv/bin/python}
HC=("$PY" -m optimizers.common.cli)
D=${OUT:-experiments/steer-vs-rl}
EXTRA=("$@")
TRUST=()  # library evolve takes --trust-checkpoint too, and no other flag of compare's
for a in "$@"; do [ "$a" = --trust-checkpoint ] && TRUST=(--trust-checkpoint); done

CAMPAIGN=steer-vs-rl
source experiments/campaign_steps.sh  # step stop|go DIR COMMAND...

GAIT_BUDGET=60000                # sim s a gait's evolution may spend (README.md: Budget)
PPO_BUDGET=$((4 * GAIT_BUDGET))  # the libraries' evolution allowance: 4 gaits
SEEDS=(0 1 2 3 4)                # docs/fairness.md: 5 seeds a method
COURSES=(--engine both)          # every suite course, the env's 60 s limit
GIF_FPS=6                        # the docs GIF's rate: about 1.6 MB a minute
# The second edition's settings, chosen on the paper problem (experiments/paper-budget-v2/tuned.toml):
# the GA's weight_sigma and parameter_change_probability, PPO's learning_rate (its reward's
# energy_weight swept too: the default, 1e-4, chosen). Neither is tuned on navigation (README.md).
TUNED=experiments/paper-budget-v2/tuned.toml
GA_OPTIONS=(--option weight_sigma=0.4 --option parameter_change_probability=0.4)
PPO_TUNED=(--option ppo.learning_rate=0.000125)  # compare takes no TOML of other entries' options
PPO_OPTIONS=()
if [ "${SMOKE:-0}" = 1 ]; then
    [ "$D" = experiments/steer-vs-rl ] && { echo "$CAMPAIGN: SMOKE=1 needs OUT=/tmp/..." >&2; exit 2; }
    GAIT_BUDGET=smoke PPO_BUDGET=480 SEEDS=(0 1) COURSES=(--engine both --courses 1 --seconds 5) GIF_FPS=2
    PPO_OPTIONS=(--option ppo.n_envs=2 --option ppo.n_steps=32 --option ppo.batch_size=32 --option ppo.n_epochs=2
                 --option ppo.n_evaluations=2)
fi
grep -q "^weight_sigma = 0.4$" $TUNED && grep -q "^parameter_change_probability = 0.4$" $TUNED &&
    grep -q "^learning_rate = 0.000125$" $TUNED && ! grep -q "reward_energy_weight" $TUNED ||
    { echo "$CAMPAIGN: $TUNED no longer holds the settings GA_OPTIONS and PPO_TUNED repeat; update run.sh" >&2; exit 2; }

for seed in "${SEEDS[@]}"; do
    # The GA's library: its integral preset on a 1 Hz base (the library's defaults), the second
    # edition's settings, every core; provenance.json records its commit, machine, wall time and
    # sessions (library.json records none).
    lib=$D/library-seed$seed
    mkdir -p "$lib"
    step go "$lib" "${HC[@]}" library evolve --out "$lib/library.json" --budget "$GAIT_BUDGET" --seed "$seed" \
        "${GA_OPTIONS[@]}" --evaluator process --provenance "$lib/provenance.json" ${TRUST[@]+"${TRUST[@]}"}
done
# PPO on the navigation env, two runs at a time: 60 s episodes (the course limit), its best chosen by
# course_progress over 5 courses an evaluation (one course alone would reward an easy draw).
step go "$D/ppo" "${HC[@]}" compare ppo --env HumanoidCrawlNavigate-v0 --fitness course_progress \
    --episode-seconds 60 --scenarios 5 --budget "$PPO_BUDGET" --seeds "${#SEEDS[@]}" "${PPO_TUNED[@]}" \
    --out "$D/ppo" --concurrent-runs 2 --suite-episodes 1 --no-progress \
    ${PPO_OPTIONS[@]+"${PPO_OPTIONS[@]}"} ${EXTRA[@]+"${EXTRA[@]}"}

# The held-out suite, both engines, each controller once it has finished: courses.json (written at
# its end, atomically) marks a scored controller.
for seed in "${SEEDS[@]}"; do
    lib=$D/library-seed$seed ppo=$D/ppo/ppo-seed$seed
    [ -f "$lib/courses.json" ] || [ ! -f "$lib/.step-done" ] ||
        attempt "library seed $seed not scored" "${HC[@]}" courses "$lib/library.json" "${COURSES[@]}" --out "$lib/courses.json"
    [ -f "$ppo/courses.json" ] || ! run_done "$ppo" ||
        attempt "ppo seed $seed not scored" "${HC[@]}" courses "$ppo" "${COURSES[@]}" --out "$ppo/courses.json"
done
"$PY" experiments/steer-vs-rl/analyse.py "$D" --seeds "${SEEDS[@]}" || exit 1

# The GIF: the library of the highest share of suite waypoints reached in PyBullet (analyse.py's
# "shown"), following the suite's first course (reset seed 2,000,000,000), its waypoints drawn.
shown=$("$PY" -c "import json, sys; print(json.load(open(sys.argv[1]))['shown'] or '')" "$D/verdict.json") || exit 1
# Made again whenever the library it shows changes (a library scored later may reach more).
if [ -n "$shown" ] && { [ ! -f "$D/course_followed.gif" ] || [ "$(cat "$D/course_followed.txt" 2>/dev/null)" != "$shown" ]; }; then
    attempt "no GIF of $shown" "${HC[@]}" library follow "$D/$shown/library.json" --seed 2000000000 \
        --gif "$D/course_followed.gif.tmp.gif" --fps "$GIF_FPS" &&
        mv "$D/course_followed.gif.tmp.gif" "$D/course_followed.gif" && echo "$shown" > "$D/course_followed.txt"
fi
