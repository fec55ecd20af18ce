#!/usr/bin/env bash
# The paper's figures at its scale with the seeds a clean separation needs (issue 46;
# experiments/paper-figures/README.md, *Added seeds*, states the plan and the rule before these
# runs): Fig. 4's preset to 10 seeds (0 to 9) and each of Fig. 7's five to 6 (0 to 5), the 18
# committed runs of seeds 0 to 2 reused, then fig4.png, fig7.png, paper_table.md and claims.md
# written anew from all the runs; then every best in MuJoCo (fig4/ and fig7/transfer.md, one 20 s
# trial a best, seconds) and direction.md by the second edition's rule (direction.py replays each
# best once, about 20 s). Resumable: run it again and it goes on where it stopped (a
# finished run is reused, an unfinished one resumed from its checkpoint). From the repository's
# root, on an otherwise idle machine:
#
#     bash experiments/paper-figures/more_seeds.sh                     # on this machine
#     bash experiments/paper-figures/more_seeds.sh --trust-checkpoint  # on another (see experiments/README.md)
#
# Stop it with SIGTERM or Ctrl-C: the run being made writes its checkpoint first.
set -uo pipefail
cd "$(dirname "$0")/../.."
if [ "$(uname -m)" = x86_64 ] && grep -qw avx2 /proc/cpuinfo 2>/dev/null; then
    # the committed runs' final evaluations record this setting: with it they are reused, not made anew
    export OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-Haswell}
fi
PY=${PYTHON:-.venv/bin/python}
CAMPAIGN=paper-figures-more-seeds
source experiments/campaign_steps.sh  # step stop|go DIR COMMAND...

mkdir -p experiments/paper-figures/.steps/more-seeds || exit 1
step go experiments/paper-figures/.steps/more-seeds "$PY" examples/paper_figures.py --scale paper \
    --fig4-seeds 10 --fig7-seeds 6 --out experiments/paper-figures --no-progress "$@"
[ -f experiments/paper-figures/.steps/more-seeds/.step-done ] || exit 1
HC=("$PY" -m optimizers.common.cli)
for fig in fig4 fig7; do
    mkdir -p experiments/paper-figures/.steps/transfer-$fig || exit 1
    step go experiments/paper-figures/.steps/transfer-$fig "${HC[@]}" transfer \
        experiments/paper-figures/runs-paper/$fig --engine mujoco
done
"$PY" experiments/paper-figures/direction.py || exit 1
