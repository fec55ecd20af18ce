#!/usr/bin/env bash
# The rest of experiments/quick-robust in one resumable command, from the repository's root, on
# an otherwise idle machine (never beside a benchmark):
#
#     bash experiments/quick-robust/finish.sh                     # on this machine
#     bash experiments/quick-robust/finish.sh --trust-checkpoint  # on another (experiments/README.md)
#
# The campaign runs with commit 69f03c4's code (its README.md, "How it was run", says why), from a worktree
# of that commit beside this checkout, made here when missing, with this checkout's .venv:
#   1. the three PPO runs at once, each into its folder (a finished one is reused, an unfinished
#      one resumes from its checkpoint; three at once make the most of 2 cores, see the README);
#   2. compare, which reuses every finished run and writes each final evaluation and the summary;
#   3. the summary again by this checkout's code (its robustness table has the nominal column).
# Stop it with SIGTERM or Ctrl-C: each PPO run writes its checkpoint first; run it again to go on.
set -uo pipefail
cd "$(dirname "$0")/../.."
ROOT=$PWD
OUT=$ROOT/experiments/quick-robust
PY=$ROOT/.venv/bin/python
CAMPAIGN=${CAMPAIGN_WORKTREE:-$ROOT/../campaign}
EXTRA=("$@")

if [ ! -d "$CAMPAIGN" ]; then
    git worktree add "$CAMPAIGN" 69f03c4 || exit 1
fi
if [ "$(git -C "$CAMPAIGN" rev-parse --short=7 HEAD)" != 69f03c4 ]; then
    echo "finish.sh: $CAMPAIGN is not at commit 69f03c4; set CAMPAIGN_WORKTREE to a worktree of it" >&2
    exit 1
fi
cd "$CAMPAIGN" || exit 1
pids=()
trap 'kill -TERM "${pids[@]}" 2>/dev/null; wait; exit 143' TERM INT
for s in 0 1 2; do
    "$PY" -m optimizers.common.cli run ppo --problem robust --budget quick --seed "$s" \
        --out "$OUT/ppo-seed$s" --no-progress "${EXTRA[@]}" &
    pids+=($!)
done
failed=0
for p in "${pids[@]}"; do
    wait "$p"
    rc=$?
    if [ "$rc" -eq 130 ] || [ "$rc" -eq 143 ]; then
        exit "$rc"
    fi
    [ "$rc" -eq 0 ] || failed=1
done
[ "$failed" -eq 0 ] || echo "finish.sh: a PPO run failed (see its folder); compare tries it again" >&2
"$PY" -m optimizers.common.cli compare ga:integral ga:sensory cma ppo --problem robust --budget quick \
    --seeds 3 --out "$OUT" --no-progress "${EXTRA[@]}" || exit $?
cd "$ROOT" && "$PY" -m optimizers.common.cli summary "$OUT"
