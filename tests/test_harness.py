"""Runs and comparisons: files, budget, seeds, resume after a real kill, failures, the final table."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import EXAMPLES
from custom_optimizer import RandomSearch
from optimizers import Budget, compare, load_controller, registry, run
from optimizers.common import final_evaluation, load_curve
from optimizers.common.storage import provenance
from optimizers.common.storage.run_files import read_jsonl


def _without_wall(curve):
    return [{k: v for k, v in line.items() if k != "wall_seconds"} for line in curve]


def test_run_writes_a_reproducible_run_folder(tmp_path, tiny_problem):
    result = run("random_search", tiny_problem, Budget(40.0), seed=3, run_dir=tmp_path / "a",
                 options={"batch_size": 4}, evaluator="serial")
    files = {p.name for p in (tmp_path / "a").iterdir()}
    assert {"run.json", "curve.jsonl", "best.json", "checkpoint.pkl", "result.json"} <= files
    spec = json.loads((tmp_path / "a" / "run.json").read_text())
    assert spec["optimizer"] == "random_search" and spec["seed"] == 3
    assert spec["config"] == {"batch_size": 4, "max_amplitude": 1.0}
    curve = load_curve(tmp_path / "a")
    assert len(curve) == 5 and result.generations == 5  # 5 batches of 4 trials x 2 s = 40 s
    assert {"sim_seconds", "wall_seconds", "best", "median"} <= set(curve[0])
    assert [c["sim_seconds"] for c in curve] == [8.0, 16.0, 24.0, 32.0, 40.0]
    assert result.sim_seconds_used <= 40.0
    # the best controller replays to the fitness the run reported (the protocol's first trial;
    # its robustness suite, asserted nothing here, at one episode a condition)
    assert final_evaluation(tmp_path / "a", tiny_problem, suite_episodes=1)["fitness"] == result.best_fitness
    controller, problem = load_controller(tmp_path / "a" / "best.json")
    assert problem == tiny_problem


def test_budget_stops_before_a_batch_that_does_not_fit(tmp_path, tiny_problem):
    result = run("random_search", tiny_problem, Budget(30.0), seed=0, run_dir=tmp_path / "r",
                 options={"batch_size": 4}, evaluator="serial")
    assert result.sim_seconds_used == 24.0  # a 4th batch (32 s) would overspend 30 s


def test_same_seed_same_result_different_seed_different(tmp_path, tiny_problem):
    kw = dict(problem=tiny_problem, budget=Budget(16.0), options={"batch_size": 4}, evaluator="serial")
    a = run("random_search", seed=1, run_dir=tmp_path / "a", **kw)
    b = run("random_search", seed=1, run_dir=tmp_path / "b", **kw)
    c = run("random_search", seed=2, run_dir=tmp_path / "c", **kw)
    assert _without_wall(load_curve(tmp_path / "a")) == _without_wall(load_curve(tmp_path / "b"))
    assert (tmp_path / "a" / "best.json").read_text() == (tmp_path / "b" / "best.json").read_text()
    assert a.best_fitness == b.best_fitness != c.best_fitness


def test_a_folder_holding_another_run_is_refused(tmp_path, tiny_problem):
    run("random_search", tiny_problem, Budget(8.0), seed=0, run_dir=tmp_path, options={"batch_size": 4},
        evaluator="serial")
    with pytest.raises(ValueError, match="holds a different run"):
        run("random_search", tiny_problem, Budget(8.0), seed=1, run_dir=tmp_path, options={"batch_size": 4},
            evaluator="serial")


def test_corrupt_checkpoint_is_one_clear_error(tmp_path, tiny_problem):
    kw = dict(problem=tiny_problem, budget=Budget(16.0), seed=0, run_dir=tmp_path,
              options={"batch_size": 4}, evaluator="serial")
    run(**{**kw, "budget": Budget(16.0)}, optimizer="random_search")
    (tmp_path / "result.json").unlink()
    (tmp_path / "checkpoint.pkl").write_bytes(b"\x80\x05garbage")
    with pytest.raises(ValueError, match="checkpoint .* is not signed, so it is not loaded"):
        run("random_search", **kw)


RUN_SCRIPT = """
import sys
from optimizers import Budget, Problem, run
run("random_search", Problem(episode_seconds=2.0, env_kwargs={{"start_time": 0.5}}), Budget(96.0), seed=5,
    run_dir=sys.argv[1], options={{"batch_size": 4}}, evaluator=sys.argv[2])
"""


@pytest.mark.parametrize("evaluator", ["serial", "process"])
def test_killed_run_resumes_to_the_uninterrupted_result(tmp_path, evaluator):
    script = RUN_SCRIPT.format(examples=str(EXAMPLES))
    subprocess.run([sys.executable, "-c", script, str(tmp_path / "whole"), evaluator], check=True)
    proc = subprocess.Popen([sys.executable, "-c", script, str(tmp_path / "cut"), evaluator],
                            start_new_session=True)
    curve = tmp_path / "cut" / "curve.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and not (curve.exists() and len(curve.read_text().splitlines()) >= 4):
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # the whole process group, pool workers too
    proc.wait()
    assert not (tmp_path / "cut" / "result.json").exists(), "killed too late: the run had finished"
    cut_at = len(curve.read_text().splitlines())
    assert 4 <= cut_at < 12
    subprocess.run([sys.executable, "-c", script, str(tmp_path / "cut"), evaluator], check=True)
    whole, resumed = load_curve(tmp_path / "whole"), load_curve(tmp_path / "cut")
    assert len(whole) == 12
    assert _without_wall(resumed) == _without_wall(whole)
    assert (tmp_path / "cut" / "best.json").read_text() == (tmp_path / "whole" / "best.json").read_text()
    # where each stretch of the budget was made: the whole run once from 0; the cut one from 0,
    # then from its last checkpoint (a generation it had logged), on this machine, by this code
    sessions = read_jsonl(tmp_path / "cut" / "sessions.jsonl")
    assert [s["from_sim_seconds"] for s in read_jsonl(tmp_path / "whole" / "sessions.jsonl")] == [0.0]
    assert [s["session"] for s in sessions] == [1, 2] and sessions[0]["from_sim_seconds"] == 0.0
    assert sessions[1]["from_sim_seconds"] in {c["sim_seconds"] for c in resumed[1:cut_at]}
    assert all(s["machine"] == provenance.machine() and s["commit"] == provenance.code_commit()["commit"]
               for s in sessions)
    # a finished run is reused, not started again: no new session
    subprocess.run([sys.executable, "-c", script, str(tmp_path / "cut"), evaluator], check=True)
    assert read_jsonl(tmp_path / "cut" / "sessions.jsonl") == sessions


class FailingSearch(RandomSearch):
    description = "Fails on its second tell (for tests)."

    def _tell(self, controllers, fitness):
        if getattr(self, "_told", False):
            raise RuntimeError("this plugin is broken on purpose")
        self._told = True
        return {}


@pytest.fixture
def failing_search():
    with registry.registered("failing_search", FailingSearch) as cls:
        yield cls


@pytest.mark.slow
def test_compare_marks_a_failing_plugin_and_goes_on(tmp_path, tiny_problem, capsys, failing_search):
    result = compare(["random_search", "failing_search"], tiny_problem, Budget(16.0), seeds=[0, 1],
                     out_dir=tmp_path, options={"random_search": {"batch_size": 4},
                                                "failing_search": {"batch_size": 4}}, evaluator="serial")
    assert sorted(r.run_dir.name for r in result.failed) == ["failing_search-seed0", "failing_search-seed1"]
    assert "broken on purpose" in (tmp_path / "failing_search-seed0" / "failed.txt").read_text()
    assert "Traceback" in (tmp_path / "failing_search-seed0" / "failed.txt").read_text()
    err = capsys.readouterr().err
    assert "run failing_search-seed0 failed: failing_search: tell() raised RuntimeError: this plugin is broken on " \
           "purpose (traceback in" in err
    for seed in (0, 1):
        final = json.loads((tmp_path / f"random_search-seed{seed}" / "final.json").read_text())
        assert final["fitness"] == result.final[f"random_search-seed{seed}"]["fitness"]
        # the suite's nudged starts really start elsewhere: an open-loop gait ends somewhere else
        assert final["suite"]["nudge_1e-2"]["episodes"] == 10
        assert final["suite"]["nudge_1e-2"]["distance"] != final["distance"]
    table = (tmp_path / "summary.md").read_text()
    assert "| random_search | 2 (0) |" in table and "| failing_search | 2 (2) |" in table
    csv = (tmp_path / "summary.csv").read_text().splitlines()
    assert csv[0].startswith("optimizer,runs,failed,fitness_median,fitness_q1,fitness_q3")
    assert (tmp_path / "curves.png").read_bytes()[:4] == b"\x89PNG"


def test_a_run_refused_before_it_claimed_its_folder_fails_alone_and_is_reported(tmp_path, tiny_problem, capsys):
    """A run folder held by another command (its run.lock locked, no run.json yet): that run is
    refused in one line, the others finish, and the comparison's report shows all of them."""
    import fcntl

    (tmp_path / "random_search-seed0").mkdir()
    held = os.open(tmp_path / "random_search-seed0" / "run.lock", os.O_RDWR | os.O_CREAT)
    try:
        fcntl.flock(held, fcntl.LOCK_EX)
        os.write(held, b"4242\n")
        result = compare(["random_search"], tiny_problem, Budget(8.0), seeds=[0, 1], out_dir=tmp_path,
                         options={"random_search": {"batch_size": 4}}, evaluator="serial", suite_episodes=1)
    finally:
        os.close(held)
    assert [r.status for r in result.runs] == ["failed", "done"]
    assert "run random_search-seed0 refused: run folder" in capsys.readouterr().err
    assert "| random_search | 2 (1) |" in (tmp_path / "summary.md").read_text()
    page = (tmp_path / "report.html").read_text()
    assert "random_search-seed0" in page and "is in use by process 4242" in page


def test_compare_rerun_reuses_finished_runs(tmp_path, tiny_problem):
    kw = dict(problem=tiny_problem, budget=Budget(8.0), seeds=[0], out_dir=tmp_path,
              options={"random_search": {"batch_size": 4}}, evaluator="serial", suite_episodes=1)
    compare(["random_search"], **kw)
    stamp = (tmp_path / "random_search-seed0" / "result.json").stat().st_mtime_ns
    compare(["random_search"], **kw)
    assert (tmp_path / "random_search-seed0" / "result.json").stat().st_mtime_ns == stamp


def test_summary_says_which_kind_of_cpu_made_each_stretch_of_each_run(tmp_path, tiny_problem):
    from optimizers.common import summarize

    compare(["random_search"], tiny_problem, Budget(8.0), [0, 1], tmp_path,
            options={"random_search": {"batch_size": 4}}, evaluator="serial", suite_episodes=1)
    here = provenance.cpu_class()
    assert f"Every run was made on one kind of CPU: {here}" in (tmp_path / "summary.md").read_text()
    # seed 1 as if resumed at 4 sim s on one machine, killed before its next checkpoint, and
    # resumed from 4 s again on another: the first of the two made nothing that was kept
    sessions = read_jsonl(tmp_path / "random_search-seed1" / "sessions.jsonl")

    def elsewhere(n: int, kind: str) -> dict:
        return {**sessions[0], "session": n, "from_sim_seconds": 4.0, "machine": {**sessions[0]["machine"],
                                                                                   "cpu_class": kind}}

    lines = (*sessions, elsewhere(2, "LostVendor AVX2"), elsewhere(3, "OtherVendor AVX2"))
    (tmp_path / "random_search-seed1" / "sessions.jsonl").write_text("\n".join(json.dumps(s) for s in lines) + "\n")
    summarize(tmp_path)
    table = (tmp_path / "summary.md").read_text()
    assert f"| random_search-seed0 | {here} from 0 s |" in table
    assert f"| random_search-seed1 | {here} from 0 s; OtherVendor AVX2 from 4 s |" in table
    # a run made before runs recorded their sessions, and a file that is not a record of them
    (tmp_path / "random_search-seed0" / "sessions.jsonl").unlink()
    (tmp_path / "random_search-seed1" / "sessions.jsonl").write_text("null\n")
    summarize(tmp_path)
    table = (tmp_path / "summary.md").read_text()
    assert "| random_search-seed0 | not recorded |" in table
    assert "| random_search-seed1 | unreadable sessions.jsonl |" in table
    (tmp_path / "random_search-seed1" / "sessions.jsonl").unlink()  # no run has a record: one line says so
    summarize(tmp_path)
    table = (tmp_path / "summary.md").read_text()
    assert "Where the runs were made is not recorded: no run has a sessions.jsonl" in table
    assert "| random_search-seed0 |" not in table
    (tmp_path / "random_search-seed1" / "sessions.jsonl").write_text("null\n")
    (tmp_path / "random_search-seed1" / "result.json").unlink()  # so that the run resumes, from its checkpoint
    with pytest.raises(ValueError, match="sessions.jsonl is corrupt; delete it to go on"):
        run("random_search", tiny_problem, Budget(8.0), seed=1, run_dir=tmp_path / "random_search-seed1",
            options={"batch_size": 4}, evaluator="serial")
    assert not (tmp_path / "random_search-seed1" / "failed.txt").exists()  # refused, not failed


def test_unknown_preset_or_option_fails_before_any_run(tmp_path, tiny_problem):
    with pytest.raises(ValueError, match="unknown option"):
        compare(["random_search"], tiny_problem, Budget(8.0), [0], tmp_path,
                options={"random_search": {"batch": 4}}, evaluator="serial")
    with pytest.raises(ValueError, match="unknown preset 'fast'"):
        compare(["random_search:fast"], tiny_problem, Budget(8.0), [0], tmp_path, evaluator="serial")
    with pytest.raises(ValueError, match="batch_size must be int"):
        compare(["random_search"], tiny_problem, Budget(8.0), [0], tmp_path,
                options={"random_search": {"batch_size": "four"}}, evaluator="serial")
    assert not list(Path(tmp_path).iterdir())


def test_ga_run_is_identical_serial_and_in_parallel(tmp_path, tiny_problem):
    from optimizers import registry

    options = registry.get("ga").SMOKE_OPTIONS
    runs = {kind: run("ga:annealed", tiny_problem, Budget(60.0), seed=2, run_dir=tmp_path / kind,
                      options=options, evaluator=kind, workers=2) for kind in ("serial", "process")}
    assert runs["serial"].best == runs["process"].best
    assert _without_wall(load_curve(tmp_path / "serial")) == _without_wall(load_curve(tmp_path / "process"))


def test_compare_refuses_a_changed_rerun_before_touching_finished_runs(tmp_path, tiny_problem):
    kw = dict(problem=tiny_problem, seeds=[0], out_dir=tmp_path, options={"random_search": {"batch_size": 4}},
              evaluator="serial", suite_episodes=1)
    compare(["random_search"], budget=Budget(8.0), **kw)
    before = (tmp_path / "random_search-seed0" / "result.json").read_text()
    with pytest.raises(ValueError, match="holds a different run"):
        compare(["random_search"], budget=Budget(16.0), **kw)
    assert (tmp_path / "random_search-seed0" / "result.json").read_text() == before


def test_a_preset_made_for_another_fitness_is_refused(tmp_path, tiny_problem):
    with pytest.raises(ValueError, match="ga:distance is meant for fitness 'distance'"):
        compare(["ga:distance"], tiny_problem, Budget(60.0), [0], tmp_path, evaluator="serial")


def test_a_blown_up_trial_is_worth_nothing(tiny_problem):
    import pybullet as p

    from optimizers import Controller, rollout
    from optimizers.common.running.runner import _Best

    env = tiny_problem.make_env()

    class EngineFault(Controller):
        """Corrupts the physics state at t = 1 s, as an engine fault would."""

        def act(self, observation, time):
            if time == 1.0:
                p.resetBaseVelocity(env.unwrapped.humanoid.body, [float("nan")] * 3,
                                    physicsClientId=env.unwrapped._client)
            return np.full(20, 0.5)

    result = rollout(env, EngineFault(), tiny_problem)
    env.close()
    assert result.terminated and result.fitness == 0.0 and result.sim_seconds < 2.0
    assert not _Best().offer(result)


def test_summary_of_a_compare_folder_runs_nothing_and_leaves_out_unfinished_runs(tmp_path, tiny_problem, capsys):
    from optimizers.common.cli import main

    compare(["random_search"], tiny_problem, Budget(8.0), [0, 1], tmp_path,
            options={"random_search": {"batch_size": 4}}, evaluator="serial", suite_episodes=1)
    table = (tmp_path / "summary.md").read_text()
    (tmp_path / "summary.md").unlink()
    (tmp_path / "random_search-seed1" / "final.json").unlink()  # computed again, by the protocol compare recorded
    run("random_search", tiny_problem, Budget(16.0), seed=2, run_dir=tmp_path / "random_search-seed2",
        options={"batch_size": 4}, evaluator="serial")
    (tmp_path / "random_search-seed2" / "result.json").unlink()  # as if still under way
    stamp = (tmp_path / "random_search-seed0" / "result.json").stat().st_mtime_ns
    assert main(["summary", str(tmp_path)]) == 0
    assert (tmp_path / "summary.md").read_text() == table and (tmp_path / "curves.png").exists()
    assert "left out, not finished: random_search-seed2" in capsys.readouterr().out
    assert (tmp_path / "random_search-seed0" / "result.json").stat().st_mtime_ns == stamp
    assert main(["summary", str(tmp_path / "random_search-seed0")]) == 2  # a run folder, not a compare folder
    assert "holds no run folders" in capsys.readouterr().err
