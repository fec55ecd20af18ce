"""``compare --concurrent-runs N``: a comparison's runs N at a time, each in a process of its
own, with the files of one run after another; stopped by SIGTERM, resumed exactly."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from custom_optimizer import RandomSearch
from optimizers import Budget, Problem, compare, registry
from optimizers.common.running.sweep import sweep

CLI = [sys.executable, "-m", "optimizers.common.cli"]
ROOT = Path(__file__).resolve().parents[1]
GA_SMOKE = dict(registry.get("ga").SMOKE_OPTIONS)
RUN_FILES = ("best.json", "final.json", "curve.jsonl", "result.json")
TINY = Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5})


def _cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(CLI + list(args), capture_output=True, text=True, cwd=cwd,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})


def _one_line_error(out: subprocess.CompletedProcess) -> str:
    assert out.returncode == 2, out.stderr
    assert len(out.stderr.strip().splitlines()) == 1 and "Traceback" not in out.stderr, out.stderr
    return out.stderr.strip()


def _files(run_dir: Path) -> dict[str, object]:
    """A run's files as a user compares them: the clock's fields left out (the curve's and the
    result's wall seconds, the final evaluation's record of nothing else)."""
    out: dict[str, object] = {}
    for name in RUN_FILES:
        text = (run_dir / name).read_text()
        if name == "curve.jsonl":
            out[name] = [{k: v for k, v in json.loads(line).items() if k != "wall_seconds"}
                         for line in text.splitlines()]
        elif name == "result.json":
            out[name] = {k: v for k, v in json.loads(text).items() if k not in ("wall_seconds", "run_dir")}
        else:
            out[name] = text
    return out


def _same_runs(a: Path, b: Path, names: list[str]) -> None:
    for name in names:
        assert _files(a / name) == _files(b / name), name


def test_two_runs_at_once_give_the_files_of_one_after_another(tmp_path, tiny_problem):
    kw = dict(problem=tiny_problem, budget=Budget(24.0), seeds=[0, 1], options={"ga": GA_SMOKE}, suite_episodes=1)
    one = compare(["ga"], out_dir=tmp_path / "one", **kw)
    two = compare(["ga"], out_dir=tmp_path / "two", concurrent_runs=2, **kw)
    assert [r.status for r in two.runs] == ["done", "done"]
    assert [(r.label, r.seed, r.best) for r in two.runs] == [(r.label, r.seed, r.best) for r in one.runs]
    assert two.final == one.final
    _same_runs(tmp_path / "one", tmp_path / "two", ["ga-seed0", "ga-seed1"])
    assert json.loads((tmp_path / "two" / "comparison.json").read_text())["concurrent_runs"] == 2
    assert "| ga | 2 (0) |" in (tmp_path / "two" / "summary.md").read_text()


@pytest.mark.slow
def test_sac_runs_at_once_are_bit_identical_to_one_after_another(tmp_path):
    """SAC, who this is for: one core a run. Its policy's weights and every file, but the clock's."""
    kw = dict(problem=TINY, budget=Budget(20.0), options={"sac": dict(registry.get("sac").SMOKE_OPTIONS)},
              suite_episodes=1, evaluator="serial")
    two = compare(["sac"], out_dir=tmp_path / "two", seeds=[0, 1], concurrent_runs=2, **kw)
    assert [r.status for r in two.runs] == ["done", "done"]
    compare(["sac"], out_dir=tmp_path / "one", seeds=[1], **kw)  # seed 1 alone: what ran beside it changes nothing
    _same_runs(tmp_path / "one", tmp_path / "two", ["sac-seed1"])
    run = "sac-seed1"
    assert (tmp_path / "two" / run / "best_actor.pt").read_bytes() == (tmp_path / "one" / run / "best_actor.pt").read_bytes()


def test_a_sweep_runs_each_settings_seeds_at_once_and_chooses_alike(tmp_path):
    kw = dict(grid={"max_amplitude": [1.0, 0.5]}, problem=TINY, budget=Budget(8.0), seeds=2,
              base_options={"batch_size": 4}, evaluator="serial")
    one = sweep("random_search", out_dir=tmp_path / "one", **kw)
    two = sweep("random_search", out_dir=tmp_path / "two", concurrent_runs=2, **kw)
    assert two.rows == one.rows and two.chosen == one.chosen
    for row in two.rows:  # each setting is a compare whose two seeds ran at once
        assert json.loads((tmp_path / "two" / row["folder"] / "comparison.json").read_text())["concurrent_runs"] == 2


def _ga_args(budget: float) -> list[str]:
    """``compare ga`` of two seeds, 2 s trials at smoke population, serial trials: a few seconds a run."""
    return ["compare", "ga", "--seeds", "2", "--budget", f"{budget:g}", "--episode-seconds", "2", "--env-kw",
            "start_time=0.5", "--evaluator", "serial", "--suite-episodes", "1", "--no-progress",
            *[f"--option=ga.{k}={v}" for k, v in GA_SMOKE.items()]]


def _wait_until(condition, seconds: float) -> None:
    deadline = time.time() + seconds
    while not condition():
        if time.time() > deadline:
            raise AssertionError("timed out")
        time.sleep(0.05)


@pytest.mark.slow
def test_sigterm_stops_every_run_and_the_rerun_resumes_each_exactly(tmp_path):
    """The signal to the command alone, as a campaign's ``kill -TERM <compare pid>`` sends it:
    forwarded to both runs' processes, each stopped as one run is; the rerun resumes both.
    (SIGINT and SIGHUP take the same path, the forward of every stopping signal as SIGTERM.)"""
    args = _ga_args(150)
    whole = _cli(*args, "--out", str(tmp_path / "whole"))
    assert whole.returncode == 0, whole.stderr
    signum = signal.SIGTERM
    cut = [*args, "--out", str(tmp_path / signum.name), "--concurrent-runs", "2"]
    proc = subprocess.Popen(CLI + cut, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})
    runs = [tmp_path / signum.name / f"ga-seed{s}" for s in (0, 1)]
    _wait_until(lambda: all((r / "checkpoint.pkl").exists() for r in runs), 120)  # both under way
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signum, err
    assert "interrupted; rerun the same command to resume" in err and "Traceback" not in err, err
    assert not any((r / "result.json").exists() for r in runs), "stopped too late: a run had finished"
    assert not any((r / "run.lock").exists() for r in runs)  # each child left its run as a stopped run does
    assert not (tmp_path / signum.name / "comparison.json").exists()
    resumed = _cli(*cut)
    assert resumed.returncode == 0, resumed.stderr
    _same_runs(tmp_path / "whole", tmp_path / signum.name, ["ga-seed0", "ga-seed1"])
    for r in runs:  # each run was started, stopped and resumed from its checkpoint
        assert len((r / "sessions.jsonl").read_text().splitlines()) == 2


def _gone(pid: int) -> bool:
    """Whether process ``pid`` has ended (gone, or a zombie not yet reaped)."""
    try:
        return "zombie" in Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError:
        return True


def _lock_holder(run: Path) -> int | None:
    """The pid in a run's lock once its process holds it and has checkpointed, else None."""
    lock = run / "run.lock"
    try:
        text = lock.read_text().strip() if (run / "checkpoint.pkl").exists() else ""
    except FileNotFoundError:
        return None
    return int(text) if text else None


@pytest.mark.slow
def test_a_killed_run_fails_alone_a_killed_command_stops_its_runs_and_reruns_finish(tmp_path):
    """Two SIGKILLs, one after the other, and nothing is lost:

    1. to one run's process (the kernel's answer to memory running out): that run is marked
       failed in one line, the other finishes;
    2. to the command alone (no forward), while the rerun resumes the failed run: the run's
       process stops itself within seconds, as on SIGTERM, its folder unlocked;
    3. the same command once more finishes it.
    """
    args = [*_ga_args(150), "--out", str(tmp_path / "c"), "--concurrent-runs", "2"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    first, second = (tmp_path / "c" / f"ga-seed{s}" for s in (0, 1))
    proc = subprocess.Popen(CLI + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    _wait_until(lambda: _lock_holder(first) is not None, 120)
    child = _lock_holder(first)  # the process that holds the run: a child, not the command
    assert child != proc.pid
    os.kill(child, signal.SIGKILL)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 1, err
    assert "run ga-seed0 failed: RuntimeError: its process ended without a result (killed by SIGKILL)" \
        in err and "1 run(s) failed: ga-seed0" in err
    assert json.loads((second / "result.json").read_text())["status"] == "done"
    status = lambda: json.loads((first / "result.json").read_text())["status"]  # noqa: E731
    assert status() == "failed"

    proc = subprocess.Popen(CLI + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    _wait_until(lambda: _lock_holder(first) not in (None, child), 120)  # the rerun's own process holds it
    child = _lock_holder(first)
    proc.kill()
    proc.communicate(timeout=60)
    _wait_until(lambda: not (first / "run.lock").exists(), 30)  # it left its run as a stopped one
    _wait_until(lambda: _gone(child), 30)
    assert status() == "failed", "killed too late: the run had finished"

    again = _cli(*args)
    assert again.returncode == 0, again.stderr
    assert all(json.loads((r / "result.json").read_text())["status"] == "done" for r in (first, second))
    assert not (first / "failed.txt").exists()


@pytest.mark.parametrize("value", ["0", "x", "-1", "1.5"])
def test_a_bad_number_of_concurrent_runs_is_one_line(tmp_path, value):
    for command in (["compare", "ga"], ["sweep", "ga", "--grid", "survivors=[2,3]"]):
        line = _one_line_error(_cli(*command, "--budget", "smoke", "--concurrent-runs", value, cwd=tmp_path))
        assert "--concurrent-runs must be an integer >= 1" in line
        assert line.endswith((f"got {value}", f"got {value!r}"))
    assert not list(tmp_path.iterdir())


def test_a_config_files_concurrent_runs_is_checked(tmp_path):
    (tmp_path / "c.toml").write_text('optimizers = ["ga"]\nconcurrent_runs = "two"\n')
    assert "concurrent_runs must be an integer" in _one_line_error(_cli("compare", "--config", str(tmp_path / "c.toml")))


def test_a_plugin_registered_in_code_is_refused_before_any_run(tmp_path, tiny_problem):
    class Mine(RandomSearch):
        description = "Registered for this test only."

    with registry.registered("mine", Mine):
        with pytest.raises(ValueError, match=r"^run mine-seed0: optimizer 'mine' is registered in code, in this process "
                                             r"only; concurrent runs need an installed or importable plugin"):
            compare(["random_search", "mine"], tiny_problem, Budget(8.0), [0], tmp_path / "c",
                    options={"random_search": {"batch_size": 4}, "mine": {"batch_size": 4}}, evaluator="serial",
                    concurrent_runs=2)
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize("value", [0, True, 2.0, "2"])
def test_compare_refuses_a_bad_number_of_concurrent_runs(tmp_path, tiny_problem, value):
    with pytest.raises(ValueError, match=r"concurrent_runs must be an integer >= 1 \(1: one run at a time"):
        compare(["ga"], tiny_problem, Budget(24.0), [0], tmp_path, options={"ga": GA_SMOKE}, concurrent_runs=value)
    assert not list(tmp_path.iterdir())
