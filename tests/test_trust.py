"""Files a user did not make run no code: crafted pickles in a checkpoint and in a PPO best, a
best.json claiming another kind or naming any env id, paths out of the folder. Runs are tied to
their folders and locked; SIGTERM is handled like SIGINT. Real files, real processes."""

from __future__ import annotations

import json
import os
import pickle
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

CLI = [sys.executable, "-m", "optimizers.common.cli"]
RUN = ["run", "random_search", "--episode-seconds", "2", "--env-kw", "start_time=0.5", "--evaluator", "serial",
       "--no-progress", "--option", "batch_size=4"]


class Payload:
    """Unpickling it creates the marker file: the stand-in for any code a crafted pickle runs."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def cli(*args, cwd=None, env=None):
    return subprocess.run(CLI + list(args), capture_output=True, text=True, cwd=cwd,
                          env={**os.environ, **(env or {})})


def wait_until(condition, seconds: float, every: float = 0.05) -> None:
    """Poll ``condition`` until it holds or ``seconds`` pass (the test's own assertions then say what failed)."""
    deadline = time.time() + seconds
    while time.time() < deadline and not condition():
        time.sleep(every)


def assert_all_exit(processes, group: int, seconds: float) -> None:
    """Every process ``processes()`` lists is gone within ``seconds`` (any left are killed with ``group``)."""
    wait_until(lambda: not processes(), seconds, every=0.2)
    left = processes()
    if left:
        os.killpg(group, signal.SIGKILL)
    assert left == []


def one_line_error(out) -> str:
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 2 and len(lines) == 1 and lines[0].startswith("humanoid-crawl: error: "), out.stderr
    return lines[0]


@pytest.fixture
def unfinished_run(tmp_path):
    """A finished run made unfinished again (its result.json removed): rerunning resumes from its checkpoint."""
    out = cli(*RUN, "--budget", "16", "--out", str(tmp_path / "run"))
    assert out.returncode == 0, out.stderr
    (tmp_path / "run" / "result.json").unlink()
    return tmp_path / "run"


def test_a_crafted_checkpoint_is_refused_before_it_is_unpickled(unfinished_run, tmp_path):
    marker = tmp_path / "PAYLOAD_RAN"
    checkpoint = unfinished_run / "checkpoint.pkl"
    honest = checkpoint.read_bytes()
    checkpoint.write_bytes(pickle.dumps(Payload(marker)))
    assert "is not signed, so it is not loaded" in one_line_error(cli(*RUN, "--budget", "16", "--out", str(unfinished_run)))
    from optimizers.common.storage import signing

    other_key = {"HUMANOID_CRAWL_KEY_FILE": str(tmp_path / "someone-else.key")}
    signed_elsewhere = subprocess.run(
        [sys.executable, "-c", "import sys; from optimizers.common.storage.signing import sign; "
         "sys.stdout.buffer.write(sign(sys.stdin.buffer.read()))"],
        input=pickle.dumps(Payload(marker)), capture_output=True, env={**os.environ, **other_key}).stdout
    checkpoint.write_bytes(signed_elsewhere)
    assert "signed with another key or was changed" in one_line_error(
        cli(*RUN, "--budget", "16", "--out", str(unfinished_run)))
    tampered = bytearray(honest)
    tampered[-5] ^= 1
    checkpoint.write_bytes(bytes(tampered))
    assert "signed with another key or was changed" in one_line_error(
        cli(*RUN, "--budget", "16", "--out", str(unfinished_run)))
    assert not marker.exists()
    checkpoint.write_bytes(honest)  # the honest one still resumes
    assert cli(*RUN, "--budget", "16", "--out", str(unfinished_run)).returncode == 0
    assert signing.MAGIC == honest[:len(signing.MAGIC)]


def test_trust_checkpoint_resumes_your_own_from_another_machine(unfinished_run, tmp_path):
    reference = json.loads((unfinished_run / "curve.jsonl").read_text().splitlines()[-1])
    other_machine = {"HUMANOID_CRAWL_KEY_FILE": str(tmp_path / "laptop.key")}
    assert "is signed with another key" in one_line_error(
        cli(*RUN, "--budget", "16", "--out", str(unfinished_run), env=other_machine))
    out = cli(*RUN, "--budget", "16", "--out", str(unfinished_run), "--trust-checkpoint", env=other_machine)
    assert out.returncode == 0, out.stderr
    assert json.loads((unfinished_run / "curve.jsonl").read_text().splitlines()[-1]) == reference


def test_a_checkpoint_of_another_run_is_refused(tmp_path):
    for seed in (0, 1):
        assert cli(*RUN, "--budget", "8", "--seed", str(seed), "--out", str(tmp_path / f"s{seed}")).returncode == 0
    (tmp_path / "s0" / "result.json").unlink()
    shutil.copy(tmp_path / "s1" / "checkpoint.pkl", tmp_path / "s0" / "checkpoint.pkl")
    assert "is of another run" in one_line_error(cli(*RUN, "--budget", "8", "--seed", "0", "--out", str(tmp_path / "s0")))


def _ppo_folder(folder: Path, marker: Path, **overrides) -> Path:
    """A PPO best.json whose every file is a crafted pickle."""
    from optimizers.common import Problem

    folder.mkdir(parents=True, exist_ok=True)
    for name in ("best_policy.pt", "best_normalization.npz", "best_model.zip", "best_vecnormalize.pkl"):
        (folder / name).write_bytes(pickle.dumps(Payload(marker)))
    doc = {"schema_version": 2, "kind": "sb3_ppo", "optimizer": {"name": "ppo", "entry_point": "optimizers.ppo:PPOTrainer"},
           "problem": Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5}).to_dict(),
           "policy": "best_policy.pt", "architecture": {"net_arch": [64, 64], "activation": "tanh"},
           "normalization": "best_normalization.npz", "epsilon": 1e-8, "clip_obs": 10.0,
           "sb3_model": "best_model.zip", "sb3_vecnormalize": "best_vecnormalize.pkl",
           "result": {"fitness": 1.0, "distance": 1.0, "energy": 1.0, "efficiency": 1.0, "sim_seconds": 2.0,
                      "terminated": False}} | overrides
    (folder / "best.json").write_text(json.dumps(doc))
    return folder / "best.json"


def test_a_crafted_ppo_best_runs_no_code_on_replay_or_summary(tmp_path):
    marker = tmp_path / "PAYLOAD_RAN"
    best = _ppo_folder(tmp_path / "cmp" / "ppo-seed0", marker)
    assert "cannot load the PPO policy" in one_line_error(cli("replay", str(best), "--strip", str(tmp_path / "s.png")))
    run_dir = best.parent  # the same file inside a compare folder a user was sent
    (run_dir / "run.json").write_text(json.dumps({"optimizer": "ppo", "problem": json.loads(best.read_text())["problem"]}))
    (run_dir / "result.json").write_text(json.dumps({"label": "ppo", "seed": 0, "run_dir": str(run_dir),
                                                     "status": "done"}))
    assert "cannot load the PPO policy" in one_line_error(cli("summary", str(tmp_path / "cmp")))
    assert not marker.exists()


def test_a_torch_archive_of_objects_is_refused_in_one_line_without_torchs_advice(tmp_path):
    """A real torch archive (not a bare pickle) whose data is an object, not tensors: refused by
    name, nothing run, and the line does not pass on torch's advice to load it with
    ``weights_only=False``."""
    import torch

    marker = tmp_path / "PAYLOAD_RAN"
    best = _ppo_folder(tmp_path / "ppo-seed0", marker)
    torch.save({"policy": Payload(marker)}, best.parent / "best_policy.pt")
    line = one_line_error(cli("replay", str(best), "--strip", str(tmp_path / "s.png")))
    assert "cannot load the PPO policy (ValueError: best_policy.pt holds objects other than tensors" in line, line
    assert "weights_only" not in line and not marker.exists()


def test_a_best_json_claiming_another_kind_or_path_or_env_id_is_refused(tmp_path):
    marker = tmp_path / "PAYLOAD_RAN"
    ga_claims_ppo = _ppo_folder(tmp_path / "a", marker, optimizer={"name": "ga",
                                                                  "entry_point": "optimizers.oscillator_ga:OscillatorGA"})
    assert "makes controllers of kind oscillator_graph, sensory_oscillator_graph, not 'sb3_ppo'" in one_line_error(
        cli("replay", str(ga_claims_ppo), "--strip", str(tmp_path / "s.png")))
    outside = _ppo_folder(tmp_path / "b", marker, policy="../a/best_policy.pt")
    assert "must be a plain file name" in one_line_error(cli("replay", str(outside), "--strip", str(tmp_path / "s.png")))
    absolute = _ppo_folder(tmp_path / "c", marker, policy=str(tmp_path / "a" / "best_policy.pt"))
    assert "must be a plain file name" in one_line_error(cli("replay", str(absolute), "--strip", str(tmp_path / "s.png")))
    doc = json.loads(ga_claims_ppo.read_text())
    doc["problem"]["env_id"] = "this:Nothing-v0"
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "best.json").write_text(json.dumps(doc))
    out = cli("replay", str(tmp_path / "d" / "best.json"), "--strip", str(tmp_path / "s.png"))
    assert "names env id 'this:Nothing-v0'" in one_line_error(out) and "Zen of Python" not in out.stdout
    assert not marker.exists()


def test_a_run_folder_is_locked_for_the_life_of_its_run(tmp_path):
    args = [*RUN, "--budget", "600", "--out", str(tmp_path / "run")]
    first = subprocess.Popen(CLI + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    lock = tmp_path / "run" / "run.lock"
    wait_until(lambda: lock.exists() and lock.read_text().strip(), 60)
    try:
        second = cli(*args)
        assert f"is in use by process {first.pid}" in one_line_error(second)
    finally:
        os.killpg(first.pid, signal.SIGKILL)
        first.wait()


def test_sigterm_is_handled_like_sigint_and_the_run_resumes(tmp_path):
    args = [*RUN, "--budget", "120", "--out", str(tmp_path / "cut")]
    assert cli(*RUN, "--budget", "120", "--out", str(tmp_path / "whole")).returncode == 0
    proc = subprocess.Popen(CLI + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    curve = tmp_path / "cut" / "curve.jsonl"
    wait_until(lambda: curve.exists() and len(curve.read_text().splitlines()) >= 2, 60)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM
    assert "interrupted; rerun the same command to resume" in err and "Traceback" not in err
    assert cli(*args).returncode == 0
    strip = [{k: v for k, v in json.loads(line).items() if k != "wall_seconds"}
             for d in ("whole", "cut") for line in (tmp_path / d / "curve.jsonl").read_text().splitlines()]
    assert strip[:len(strip) // 2] == strip[len(strip) // 2:]


@pytest.mark.parametrize("toml, message", [
    ('fitnes = "distance"\n', "unknown key(s) ['fitnes']"),
    ("budget = [40]\n", "budget must be a string or an integer or a number"),
    ("options = 5\n", "options must be a table"),
    ("[options]\nrandom_search = 3\n", "[options.random_search] must be a table"),
])
def test_a_config_file_with_unknown_keys_or_wrong_types_is_refused(tmp_path, toml, message):
    (tmp_path / "c.toml").write_text(toml)
    assert message in one_line_error(cli("run", "random_search", "--config", str(tmp_path / "c.toml")))


def test_an_unexpected_error_is_one_line_and_debug_shows_the_traceback(tmp_path):
    (tmp_path / "best.json").write_text(json.dumps({"schema_version": 2, "kind": "oscillator_graph",
                                                    "problem": {"episode_seconds": "x"}, "controller": []}))
    plain = cli("replay", str(tmp_path / "best.json"))
    one_line_error(plain)
    debug = cli("--debug", "replay", str(tmp_path / "best.json"))
    assert debug.returncode == 2 and "Traceback" in debug.stderr


def test_pool_workers_exit_when_the_main_process_is_killed(tmp_path):
    """SIGKILL of the main process alone (not its group): the pool workers, the forkserver and the
    resource tracker are gone a few seconds later, not left as orphans."""
    args = ["run", "ga", "--episode-seconds", "2", "--env-kw", "start_time=0.5", "--no-progress", "--budget", "2000",
            "--option", "population_size=4", "--option", "survivors=2", "--option", "offspring_per_survivor=1",
            "--option", "generations=1000", "--out", str(tmp_path / "run")]
    main = subprocess.Popen(CLI + args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    curve = tmp_path / "run" / "curve.jsonl"
    wait_until(lambda: curve.exists() and curve.read_text().strip(), 60)

    def group() -> list[int]:
        ps = subprocess.run(["ps", "-o", "pid=", "-g", str(main.pid)], capture_output=True, text=True).stdout
        return [int(p) for p in ps.split() if int(p) != main.pid]

    assert len(group()) >= 3  # forkserver, resource tracker, workers
    os.kill(main.pid, signal.SIGKILL)
    main.wait()
    assert_all_exit(group, main.pid, 10)


@pytest.mark.skipif(os.geteuid() != 0 or shutil.which("mount") is None, reason="mounting a small tmpfs needs root")
@pytest.mark.parametrize("suffix", ["mp4", "gif"])
def test_a_video_on_a_full_disk_is_reported_and_leaves_no_file(tmp_path, suffix):
    from optimizers.common import Problem, save_controller
    from optimizers.common.graphs.oscillator_bank import OscillatorBank

    import numpy as np

    problem = Problem(episode_seconds=4.0, env_kwargs={"start_time": 0.5})
    save_controller(tmp_path / "best.json", OscillatorBank.from_vector(np.full(60, 0.3), 1, True).controller(), problem)
    tiny = tmp_path / "tiny"
    tiny.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=32k", "tmpfs", str(tiny)], capture_output=True).returncode:
        pytest.skip("this machine does not let a test mount a tmpfs")
    try:
        out = cli("replay", str(tmp_path / "best.json"), f"--{suffix}", str(tiny / f"gait.{suffix}"))
        assert f"writing {tiny / f'gait.{suffix}'} failed" in one_line_error(out) and "wrote" not in out.stdout
        assert list(tiny.iterdir()) == []
    finally:
        subprocess.run(["umount", str(tiny)], check=True)


def test_a_saved_graph_beyond_the_schemas_limits_is_refused(tmp_path):
    from optimizers.common import Problem

    nodes = [{"frequency_hz": 1.0, "offset_rad": 0.0}] * 1001
    doc = {"schema_version": 2, "kind": "oscillator_graph", "problem": Problem().to_dict(),
           "controller": {"nodes": nodes, "edges": []}}
    (tmp_path / "big.json").write_text(json.dumps(doc))
    assert "at most 1000 nodes" in one_line_error(cli("replay", str(tmp_path / "big.json")))
    doc["controller"] = {"nodes": nodes[:1], "edges": [{"source": 0, "target": "left_knee_flexion", "weight": 1e20}]}
    (tmp_path / "big.json").write_text(json.dumps(doc))
    assert "every weight must be a number of magnitude <= 1000" in one_line_error(cli("replay", str(tmp_path / "big.json")))


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_a_local_ray_leaves_no_process_when_the_main_process_is_killed(tmp_path, sig):
    """SIGKILL or SIGTERM of the main process alone: the local Ray it started (head processes,
    agents, actors) is gone a few seconds later; SIGTERM ends as Ctrl-C does, without Ray's
    C++ stack dump."""
    args = ["run", "ga", "--evaluator", "ray", "--workers", "2", "--episode-seconds", "2", "--env-kw", "start_time=0.5",
            "--no-progress", "--budget", "2000", "--option", "population_size=4", "--option", "survivors=2",
            "--option", "offspring_per_survivor=1", "--option", "generations=1000", "--out", str(tmp_path / "run")]
    main = subprocess.Popen(CLI + args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    curve = tmp_path / "run" / "curve.jsonl"
    wait_until(lambda: curve.exists() and curve.read_text().strip(), 120)

    def session() -> list[int]:
        ps = subprocess.run(["ps", "-eo", "pid=,sess=,stat="], capture_output=True, text=True).stdout.split("\n")
        return [int(f[0]) for f in (line.split() for line in ps) if len(f) == 3 and int(f[1]) == main.pid
                and int(f[0]) != main.pid and not f[2].startswith("Z")]

    assert len(session()) >= 4, "Ray did not start"
    os.kill(main.pid, sig)
    _, err = main.communicate(timeout=60)
    if sig == signal.SIGTERM:
        assert main.returncode == 128 + signal.SIGTERM and "interrupted; rerun the same command" in err
        assert "SIGTERM received" not in err and "failed" not in err
    assert_all_exit(session, main.pid, 15)


@pytest.mark.parametrize("controller, message", [
    ([], "an oscillator graph is"),
    ({"nodes": [{"frequency_hz": 1.0, "offset_rad": 0.0}],
      "edges": [{"source": 1e20, "target": "left_knee_flexion", "weight": 0.5}]}, "corrupt oscillator_graph controller"),
    ({"nodes": [{"frequency_hz": "fast", "offset_rad": 0.0}], "edges": []}, "every frequency_hz must be a number"),
])
def test_a_malformed_graph_is_one_line(tmp_path, controller, message):
    from optimizers.common import Problem

    (tmp_path / "best.json").write_text(json.dumps({"schema_version": 2, "kind": "oscillator_graph",
                                                    "problem": Problem().to_dict(), "controller": controller}))
    assert message in one_line_error(cli("replay", str(tmp_path / "best.json")))


def test_a_lock_that_is_a_symlink_is_refused_and_its_target_left_alone(tmp_path):
    precious = tmp_path / "precious.txt"
    precious.write_text("keep me")
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "run.lock").symlink_to(precious)
    assert "cannot be used as the run's lock" in one_line_error(cli(*RUN, "--budget", "8", "--out", str(tmp_path / "run")))
    assert precious.read_text() == "keep me"


def test_a_checkpoint_key_of_the_wrong_length_is_refused(tmp_path):
    empty = tmp_path / "empty.key"
    empty.write_bytes(b"")
    out = cli(*RUN, "--budget", "8", "--out", str(tmp_path / "run"), env={"HUMANOID_CRAWL_KEY_FILE": str(empty)})
    assert "is not 32 bytes" in one_line_error(out) and "pickling" not in out.stderr


def test_a_finished_run_leaves_no_lock_and_a_piped_run_no_progress_bar(tmp_path):
    out = subprocess.run(CLI + [a for a in RUN if a != "--no-progress"] + ["--budget", "8", "--out", str(tmp_path / "run")],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert not (tmp_path / "run" / "run.lock").exists()
    assert "\r" not in out.stderr and "\x1b[" not in out.stderr
