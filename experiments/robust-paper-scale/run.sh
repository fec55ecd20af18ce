#!/usr/bin/env bash
# Robust gaits at the paper's scale, in two engines (issue 51; experiments/robust-paper-scale/README.md),
# in its order, each step resumable: run it again and it goes on where it stopped (a step that exited
# cleanly is skipped, a finished run reused, an unfinished one resumed from its checkpoint, a failed
# one tried again). From the repository's root, on an otherwise idle machine with MuJoCo installed:
#
#     bash experiments/robust-paper-scale/run.sh                     # on this machine
#     bash experiments/robust-paper-scale/run.sh --trust-checkpoint  # on another (see experiments/README.md)
#
# Stop it with SIGTERM or Ctrl-C: the run being made writes its checkpoint first. A run folder is
# finished when its result.json says done and its final.json is written; each is taken on as soon
# as it is, so one run that fails (and is tried again by the next call) holds up no other.
#   1. each finished flat run of experiments/paper-budget-v2 (ga:integral and cma, seeds 0 to 4,
#      made by that campaign, which this one is queued after) copied into flat-mujoco/ (its files,
#      not its checkpoint; the folder is left as it is; a copy is made again if its source's files
#      change) and replayed in MuJoCo with the whole robustness suite (`transfer --suite-episodes
#      10`), one step a run; a flat run not finished yet is named as missing in verdict.md;
#   2. the robust problem: ga:integral, ga:sensory, cma, 5 seeds (0 to 4), the paper budget
#      (robust.toml);
#   3. each of its finished runs replayed in MuJoCo with the suite, as in 1, one step a run;
#   4. the cross-engine problem: ga:integral, ga:sensory, 5 seeds, the paper budget
#      (cross-engine.toml); its final evaluations hold both engines' suites already;
#   5. verdict.md (verdict.py: the six rows stated in the README, exact two-sided permutation
#      tests, Holm's correction over them), written anew each time from the runs' files;
#   6. survivor.md and survivor.png (survivor.py): the moonshot's gait, its strip in each engine
#      and its suite table (two trials, seconds).
# Arguments go to both compares (flags win over the TOML files): e.g. `--workers 2`. For a dry run
# of the whole pipeline at a toy size into another folder (not the campaign; about 10 minutes):
#     OUT=/tmp/rps SUITE_EPISODES=1 bash experiments/robust-paper-scale/run.sh --budget 480 --seeds 2 \
#         --episode-seconds 4 --option ga:integral.population_size=4 --option ga:integral.survivors=2 \
#         --option ga:integral.offspring_per_survivor=1 --option ga:sensory.population_size=4 \
#         --option ga:sensory.survivors=2 --option ga:sensory.offspring_per_survivor=1
set -uo pipefail
cd "$(dirname "$0")/../.."
if [ "$(uname -m)" = x86_64 ] && grep -qw avx2 /proc/cpuinfo 2>/dev/null; then
    export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell}  # CMA-ES's numbers on every AVX2/AVX-512 CPU: see evidence_at_scale.sh
fi
PY=${PYTHON:-.venv/bin/python}
HC=("$PY" -m optimizers.common.cli)
HERE=experiments/robust-paper-scale
OUT=${OUT:-$HERE}
FLAT=${FLAT:-experiments/paper-budget-v2}
SUITE_EPISODES=${SUITE_EPISODES:-10}
EXTRA=("$@")

CAMPAIGN=robust-paper-scale
source experiments/campaign_steps.sh  # step stop|go DIR COMMAND...

"$PY" -c "import mujoco" 2>/dev/null || {
    echo "$CAMPAIGN: MuJoCo is not installed (pip install 'humanoid-crawl[mujoco]'): the campaign needs both engines" >&2
    exit 1
}
mkdir -p "$OUT/flat-mujoco" || exit 1

# Whether run folder $1 is finished: its result.json says done and its final.json is written.
finished() { [ -f "$1/final.json" ] && run_done "$1"; }

# 1. The flat runs' bests in MuJoCo, suite included, from copies of their files.
if [ -f "$FLAT/comparison.json" ] && ! cmp -s "$FLAT/comparison.json" "$OUT/flat-mujoco/comparison.json"; then
    cp "$FLAT/comparison.json" "$OUT/flat-mujoco/" || exit 1
fi
for src in "$FLAT"/ga-integral-seed* "$FLAT"/cma-seed*; do
    finished "$src" || continue  # not yet: verdict.md names it
    dst=$OUT/flat-mujoco/$(basename "$src")
    for f in run.json best.json result.json final.json; do
        if ! cmp -s "$src/$f" "$dst/$f"; then  # new, or its source made again: copied anew, replayed anew
            rm -rf "$dst.tmp" && mkdir -p "$dst.tmp" || exit 1
            for g in run.json best.json result.json final.json curve.jsonl sessions.jsonl; do
                if [ -f "$src/$g" ]; then cp "$src/$g" "$dst.tmp/" || exit 1; fi
            done
            rm -rf "$dst" && mv "$dst.tmp" "$dst" || exit 1
            break
        fi
    done
    step go "$dst" "${HC[@]}" transfer "$dst" --engine mujoco --suite-episodes "$SUITE_EPISODES" --evaluator process
done

# 2. and 3. The robust problem, then each of its finished runs' bests in MuJoCo, suite included.
step go "$OUT/robust" "${HC[@]}" compare --config $HERE/robust.toml --out "$OUT/robust" --suite-episodes "$SUITE_EPISODES" \
    --no-progress ${EXTRA[@]+"${EXTRA[@]}"}
for run in "$OUT"/robust/*-seed*; do
    finished "$run" || continue  # failed or unfinished: tried again by the compare above on the next call
    step go "$run" "${HC[@]}" transfer "$run" --engine mujoco --suite-episodes "$SUITE_EPISODES" --evaluator process
done
# A run folder's transfer leaves the comparison's summary.md and report as compare wrote them: once
# every run is done, written again with the MuJoCo columns (from each run's transfer.json).
if [ -f "$OUT/robust/.step-done" ]; then
    attempt "$OUT/robust/summary.md not written again" "${HC[@]}" summary "$OUT/robust" > /dev/null
fi

# 4. The cross-engine problem.
step go "$OUT/cross-engine" "${HC[@]}" compare --config $HERE/cross-engine.toml --out "$OUT/cross-engine" \
    --suite-episodes "$SUITE_EPISODES" --no-progress ${EXTRA[@]+"${EXTRA[@]}"}

# 5. Written anew each time from the runs' files (instant); a run not yet measured is named in it.
"$PY" $HERE/verdict.py --flat "$FLAT" --flat-mujoco "$OUT/flat-mujoco" --robust "$OUT/robust" \
    --cross "$OUT/cross-engine" --out "$OUT/verdict.md" || exit 1
# 6. The surviving gait's strips and suite table, anew each time (two 20 s trials).
"$PY" $HERE/survivor.py --flat "$FLAT" --flat-mujoco "$OUT/flat-mujoco" --robust "$OUT/robust" \
    --cross "$OUT/cross-engine" --out "$OUT" || exit 1
