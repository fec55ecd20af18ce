# The steps of a campaign script (experiments/evidence_at_scale.sh, experiments/paper-budget-v2/run.sh),
# sourced by each: `step stop|go DIR COMMAND...` runs COMMAND unless DIR/.step-done exists, and marks
# DIR done if it exits 0. Interrupted (exit 130 or 143): the script stops, and its next call resumes
# there. Failed: `stop` ends the script (a sweep whose choice decides the rest), `go` goes on (a
# comparison with a failed run, tried again on the next call). `attempt WHAT COMMAND...` runs a
# command that leaves its own mark (a file it writes at its end): interrupted, the script stops;
# failed, it says WHAT was not done and goes on. `run_done RUN_DIR`: whether a run's result.json
# says done (a failed run's says failed). Messages start with $CAMPAIGN.
#
# Sourced from the repository's root, it also puts that root first on PYTHONPATH: a campaign runs
# its own checkout's code, examples/*.py included, even when the virtual environment's editable
# install points at another checkout (a git worktree beside it, say, where code goes on changing).

export PYTHONPATH="$PWD${PYTHONPATH:+:$PYTHONPATH}"

step() {
    local on_failure=$1 dir=$2
    shift 2
    if [ -f "$dir/.step-done" ]; then
        echo "$CAMPAIGN: $dir is done (delete $dir/.step-done to run it again)"
        return 0
    fi
    "$@"
    local rc=$?
    if [ "$rc" -eq 130 ] || [ "$rc" -eq 143 ]; then
        exit "$rc"
    elif [ "$rc" -eq 0 ]; then
        touch "$dir/.step-done"
    elif [ "$on_failure" = stop ]; then
        echo "$CAMPAIGN: $dir exited $rc (a failed or refused run, see above); stopping: fix it and" \
             "rerun, or accept its choice as it stands with: touch $dir/.step-done" >&2
        exit "$rc"
    else
        echo "$CAMPAIGN: $dir exited $rc (a failed or refused run, see above); going on" >&2
    fi
}

attempt() {
    local what=$1
    shift
    "$@"
    local rc=$?
    case $rc in
        0) return 0 ;;
        130|143) exit "$rc" ;;
        *) echo "$CAMPAIGN: $what (exit $rc); going on" >&2; return "$rc" ;;
    esac
}

run_done() {
    [ -f "$1/result.json" ] && "${PY:-.venv/bin/python}" -c \
        'import json, sys; sys.exit(json.load(open(sys.argv[1])).get("status") != "done")' "$1/result.json" 2>/dev/null
}
