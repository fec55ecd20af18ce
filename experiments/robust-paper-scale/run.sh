#!/usr/bin/env bash
# Robust gaits at the paper's scale, in two engines (issue 51; experiments/robust-paper-scale/README.md),
# in its order, each step resumable: run it again and it goes on where it stopped (a step that exited
# cleanly is skipped, a finished run reused, an unfinished one resumed from its checkpoint, a failed
# one tried again). From the repository's root, on an otherwise idle machine with MuJoCo installed:
#
#     bash experiments/robust-paper-scale/run.sh                     # on this machine
#     bash experiments/robust-paper-scale/run.sh --trust-checkpoint  # on another (see experiments/README.md)
#
# Stop it with SIGTERM or Ctrl-C: the run being made writes its checkpoint first.
#   1. the committed flat paper-budget runs' bests (experiments/paper-budget: ga:integral and cma,
#      seeds 0 to 2) copied into flat-mujoco/ (their files, not their checkpoints; the committed
#      folder is left as it is) and replayed in MuJoCo with the whole robustness suite
#      (`transfer --suite-episodes 10`), one step a run;
#   2. the robust problem: ga:integral, ga:sensory, cma, 3 seeds, the paper budget (robust.toml);
#   3. its bests replayed in MuJoCo with the suite, as in 1;
#   4. the cross-engine problem: ga:integral, ga:sensory, 3 seeds, the paper budget
#      (cross-engine.toml); its final evaluations hold both engines' suites already;
#   5. verdict.md (verdict.py: the six rows stated in the README, exact two-sided permutation
#      tests, Holm's correction over them), written anew each time from the runs' files;
#   6. survivor.md and survivor.png (survivor.py): the gait of the highest lower engine's robust
#      fitness, its strip in each engine and its suite table (two trials, seconds).
# Arguments go to both compares (flags win over the TOML files): e.g. `--workers 2`. For a dry run
# of the whole pipeline at a toy size into another folder (not the campaign; about 6 minutes):
#     OUT=/tmp/rps SUITE_EPISODES=1 bash experiments/robust-paper-scale/run.sh --budget 480 --seeds 1 \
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
FLAT=${FLAT:-experiments/paper-budget}
SUITE_EPISODES=${SUITE_EPISODES:-10}
EXTRA=("$@")

CAMPAIGN=robust-paper-scale
source experiments/campaign_steps.sh  # step stop|go DIR COMMAND...

"$PY" -c "import mujoco" 2>/dev/null || {
    echo "$CAMPAIGN: MuJoCo is not installed (pip install 'humanoid-crawl[mujoco]'): the campaign needs both engines" >&2
    exit 1
}
mkdir -p "$OUT/flat-mujoco" "$OUT/.steps/robust-mujoco" || exit 1

# 1. The flat runs' bests in MuJoCo, suite included, from copies of their files.
[ -f "$FLAT/comparison.json" ] && cp -n "$FLAT/comparison.json" "$OUT/flat-mujoco/"
for src in "$FLAT"/ga-integral-seed* "$FLAT"/cma-seed*; do
    [ -f "$src/result.json" ] || continue
    dst=$OUT/flat-mujoco/$(basename "$src")
    if [ ! -f "$dst/best.json" ]; then
        mkdir -p "$dst.tmp" || exit 1
        for f in run.json best.json result.json final.json curve.jsonl sessions.jsonl; do
            [ -f "$src/$f" ] && cp "$src/$f" "$dst.tmp/"
        done
        rm -rf "$dst" && mv "$dst.tmp" "$dst" || exit 1
    fi
    step go "$dst" "${HC[@]}" transfer "$dst" --engine mujoco --suite-episodes "$SUITE_EPISODES" --evaluator process
done

# 2. and 3. The robust problem, then its bests in MuJoCo, suite included.
step go "$OUT/robust" "${HC[@]}" compare --config $HERE/robust.toml --out "$OUT/robust" --suite-episodes "$SUITE_EPISODES" \
    --no-progress ${EXTRA[@]+"${EXTRA[@]}"}
if [ -f "$OUT/robust/.step-done" ]; then  # only once every run is finished and evaluated
    step go "$OUT/.steps/robust-mujoco" "${HC[@]}" transfer "$OUT/robust" --engine mujoco \
        --suite-episodes "$SUITE_EPISODES" --evaluator process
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
