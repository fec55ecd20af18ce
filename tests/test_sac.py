"""SAC through the harness, for real (PyBullet, SB3), on a tiny budget: it stops by itself within
its budget, a killed run resumes to the uninterrupted result (the replay buffer, the optimisers,
the entropy coefficient and the generators restored from plain arrays), its best replays from
plain files, and bad input (a zero update ratio, a buffer the memory cannot hold, a checkpoint of
another run) ends in one line with nothing lost."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from optimizers.common.running import runner as harness
from optimizers.common import Budget, Problem, config_from_dict, load_controller, rollout
from optimizers.common.running.runner import HarnessTrainingContext
from optimizers.sac import KIND, POLICY_FILE, SACConfig, SACTrainer, buffer
from optimizers.sac.checkpoint import FORMAT
from optimizers.sac.compiled_update import cpp_compiler

NEEDS_COMPILER = pytest.mark.skipif(cpp_compiler() is None, reason="compile_update needs a C++ compiler: apt-get install g++")

PROBLEM = Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5})
BUDGET = Budget(40.0)
SMOKE = dict(SACTrainer.SMOKE_OPTIONS)


def _cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "optimizers.common.cli", *args], capture_output=True, text=True,
                          cwd=cwd, env={**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])})


def _error_line(out: subprocess.CompletedProcess) -> str:
    """The CLI's one error line: a refusal (exit status 2), or a run failed (1) before its first step."""
    assert out.returncode in (1, 2), out.stderr
    start = "humanoid-crawl: error: " if out.returncode == 2 else "run run failed: "
    errors = [line for line in out.stderr.splitlines() if line.startswith(start)]
    assert len(errors) == 1 and len(out.stderr.splitlines()) <= 2, out.stderr  # at most the smoke note besides
    return errors[0]


def _without_wall(curve: list[dict]) -> list[dict]:
    return [{k: v for k, v in p.items() if k != "wall_seconds"} for p in curve]


def _actor(run_dir: Path) -> dict[str, torch.Tensor]:
    return torch.load(run_dir / POLICY_FILE, weights_only=True)


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    root = tmp_path_factory.mktemp("sac")
    return harness.run("sac", PROBLEM, BUDGET, seed=0, run_dir=root / "run", options=SMOKE)


@pytest.mark.slow
def test_stops_within_its_budget_and_trains(finished):
    assert finished.sim_seconds_used <= BUDGET.sim_seconds
    # and spends it: no further step (1/60 s) and the final evaluation would fit
    assert finished.sim_seconds_used > BUDGET.sim_seconds - 1 / PROBLEM.control_hz
    curve = harness.load_curve(finished.run_dir)
    assert curve[-1]["sim_seconds"] == finished.sim_seconds_used
    saved = harness._load_checkpoint(finished.run_dir / "checkpoint.npz", plain=True)
    assert saved["trainer"]["sac"]["format"] == FORMAT
    assert saved["trainer"]["sac"]["numbers"]["n_updates"] > 0  # past learning_starts: it updated


@pytest.mark.slow
def test_best_json_replays_from_plain_files_to_the_logged_fitness(finished):
    doc = json.loads((finished.run_dir / "best.json").read_text())
    assert doc["kind"] == KIND and doc["policy"] == POLICY_FILE and doc["normalization"] == "best_normalization.npz"
    assert not list(finished.run_dir.glob("*.pkl"))  # no pickle at all, the checkpoint neither (plain .npz)
    assert not list(finished.run_dir.glob("*.zip"))
    controller, problem = load_controller(finished.run_dir / "best.json")
    assert problem == PROBLEM
    env = problem.make_env()
    try:
        replayed = rollout(env, controller, problem)
    finally:
        env.close()
    assert replayed.fitness == doc["result"]["fitness"] == finished.best_fitness
    assert replayed.to_dict() == doc["result"]


def test_the_loader_refuses_another_policys_weights_in_one_line(finished, tmp_path):
    folder = tmp_path / "sent"
    folder.mkdir()
    for f in ("best.json", POLICY_FILE, "best_normalization.npz"):
        (folder / f).write_bytes((finished.run_dir / f).read_bytes())
    doc = json.loads((folder / "best.json").read_text())
    doc["architecture"]["net_arch"] = [64, 64]  # the weights are of (32, 32)
    (folder / "best.json").write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="cannot load the SAC policy .*not this policy's weights|not of this "
                                         "architecture") as e:
        load_controller(folder / "best.json")
    assert "\n" not in str(e.value)


RUN_SCRIPT = """
import sys
from optimizers import Budget, Problem, run
from optimizers.sac import SACTrainer
run("sac", Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5}), Budget(float(sys.argv[2])), seed=4,
    run_dir=sys.argv[1], options={**SACTrainer.SMOKE_OPTIONS, "checkpoint_seconds": 2.0})
"""


@pytest.mark.slow
def test_killed_run_resumes_to_the_uninterrupted_result(tmp_path):
    """Killed mid-run (SIGKILL), a SAC run resumes from its last checkpoint, mid-episode, with a
    filled replay buffer and updates behind it, and ends with the uninterrupted run's curve,
    best and actor weights."""
    budget = "30"
    script = [sys.executable, "-c", RUN_SCRIPT]
    subprocess.run([*script, str(tmp_path / "whole"), budget], check=True)
    proc = subprocess.Popen([*script, str(tmp_path / "cut"), budget], start_new_session=True)

    def mid_training_checkpoint() -> dict | None:
        try:
            saved = harness._load_checkpoint(tmp_path / "cut" / "checkpoint.npz", plain=True)
        except (FileNotFoundError, ValueError):
            return None
        trainer = saved["trainer"]
        under_way = all(journal.actions for journal in trainer["episodes"])
        updated = trainer["sac"]["numbers"]["n_updates"] > 0
        return saved if saved["sim_seconds_used"] >= float(budget) / 3 and under_way and updated else None

    deadline = time.time() + 120
    while time.time() < deadline and mid_training_checkpoint() is None:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (tmp_path / "cut" / "result.json").exists(), "killed too late: the run had finished"
    saved = mid_training_checkpoint()
    assert saved is not None and saved["sim_seconds_used"] < float(budget)
    np.random.seed(12345)  # nothing of this process reaches the resumed one; there, neither may the seed
    subprocess.run([*script, str(tmp_path / "cut"), budget], check=True)
    whole, resumed = (harness.load_curve(tmp_path / d) for d in ("whole", "cut"))
    assert len(whole) >= 2 and _without_wall(whole) == _without_wall(resumed)
    assert (tmp_path / "cut" / "best.json").read_text() == (tmp_path / "whole" / "best.json").read_text()
    a, b = _actor(tmp_path / "whole"), _actor(tmp_path / "cut")
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    # ... and the whole training state at the end, the buffer and the critics included
    ends = [harness._load_checkpoint(tmp_path / d / "checkpoint.npz", plain=True)["trainer"]["sac"]
            for d in ("whole", "cut")]
    assert ends[0]["arrays"] == ends[1]["arrays"] and ends[0]["numbers"] == ends[1]["numbers"]
    sessions = harness.read_sessions(tmp_path / "cut" / harness.SESSIONS_FILE)
    assert [s["from_sim_seconds"] for s in sessions] == [0.0, saved["sim_seconds_used"]]


@pytest.mark.slow
def test_run_sac_budget_smoke_works_and_its_best_replays_in_a_fresh_process(tmp_path):
    out = _cli("run", "sac", "--budget", "smoke", "--out", str(tmp_path / "run"), cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    replay = _cli("replay", str(tmp_path / "run" / "best.json"), "--strip", str(tmp_path / "strip.png"),
                  "--strip-frames", "2", cwd=tmp_path)
    best = json.loads((tmp_path / "run" / "best.json").read_text())
    assert replay.returncode == 0, replay.stderr
    assert f"distance {best['result']['distance']:.3f} m" in replay.stdout


class _Interrupted(BaseException):
    """Stands for a kill: raised right after a checkpoint is written."""


@pytest.mark.slow
@pytest.mark.parametrize("options", [{"n_envs": 2}, {"normalize_observations": False, "ent_coef": 0.05},
                                     {"train_freq": 2, "gradient_steps": -1, "linear_learning_rate": False},
                                     pytest.param({"compile_update": True}, marks=NEEDS_COMPILER)],
                         ids=["two-envs", "raw-observations-fixed-entropy", "gradient-steps-of-the-rollout",
                              "compiled-update"])
def test_every_setting_resumes_identically_from_a_checkpoint(tmp_path, monkeypatch, options):
    """Stopped after its third checkpoint and run again, a run of another layout (two
    environments in worker processes), without observation normalisation or a learned entropy
    coefficient, with SB3's gradient_steps=-1, or with the compiled update (compiled again in the
    resumed run: one seed, one result), ends as the uninterrupted run does."""
    options, budget = {**SMOKE, "checkpoint_seconds": 4.0, **options}, Budget(20.0)
    whole = harness.run("sac", PROBLEM, budget, seed=2, run_dir=tmp_path / "whole", options=options)
    save = HarnessTrainingContext.save_checkpoint
    saves = []

    def save_then_stop(ctx, state):
        save(ctx, state)
        saves.append(ctx.sim_seconds_used)
        if len(saves) == 3:
            raise _Interrupted

    monkeypatch.setattr(HarnessTrainingContext, "save_checkpoint", save_then_stop)
    with pytest.raises(_Interrupted):
        harness.run("sac", PROBLEM, budget, seed=2, run_dir=tmp_path / "cut", options=options)
    monkeypatch.setattr(HarnessTrainingContext, "save_checkpoint", save)
    np.random.seed(12345)
    torch.manual_seed(12345)  # the process's generators disturbed in between must not matter
    resumed = harness.run("sac", PROBLEM, budget, seed=2, run_dir=tmp_path / "cut", options=options)
    assert _without_wall(harness.load_curve(tmp_path / "cut")) == _without_wall(harness.load_curve(tmp_path / "whole"))
    assert resumed.best == whole.best and resumed.sim_seconds_used == whole.sim_seconds_used
    a, b = _actor(tmp_path / "whole"), _actor(tmp_path / "cut")
    assert all(torch.equal(a[k], b[k]) for k in a)


def test_the_bench_times_sacs_own_phases_and_leaves_nothing_patched(tmp_path):
    """SAC's bench plan, at its smoke options on a short budget: the rates come from the phases its
    timer reported (one training phase, one update each train_freq steps), and SB3's methods are
    their own again afterwards."""
    import dataclasses
    from contextlib import contextmanager

    from stable_baselines3 import SAC

    from optimizers.common import TRAINING_PHASE, UPDATE_PHASE, BenchSetting
    from optimizers.common.running import benchmark

    from optimizers.sac import SACConfig

    _, plan = benchmark.trainer_plans()["sac"]
    assert set(plan.settings) == {"SAC, SB3's update", "SAC, update compiled (compile_update)",
                                  "SAC compiled, 4 envs, 4 gradient steps"}
    for setting in plan.settings.values():  # every setting at rl-zoo3's one gradient step a transition
        config = SACConfig(**{k: v for k, v in setting.options.items()})
        assert config.gradient_steps / (config.train_freq * config.n_envs) == 1
    reported: list[str] = []

    @contextmanager
    def recorded(timer):
        with plan.timed_phases(lambda phase, seconds: (reported.append(phase), timer(phase, seconds))):
            yield

    tiny = dataclasses.replace(plan, settings={"tiny": BenchSetting({**SMOKE, "n_evaluations": 1})}, reference="tiny",
                               also_against_raw=(), ratios=(), timed_phases=recorded)
    learn, train = SAC.learn, SAC.train
    whole, training, steady = benchmark.timed_run("sac", tiny, "tiny", tmp_path / "run", budget_seconds=24.0)
    assert (SAC.learn, SAC.train) == (learn, train)
    assert reported.count(TRAINING_PHASE) == 1 and reported.count(UPDATE_PHASE) >= 2
    assert whole > 0 and 0 < training <= steady


def test_describe_sac_lists_every_option_with_its_source(tmp_path):
    out = _cli("describe", "sac", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    assert "options (SACConfig; --option KEY=VALUE)" in out.stdout and "compiled       {'compile_update': True}" in out.stdout
    for field in ("learning_rate: float = 0.0003", "buffer_size: int = 1000000", "batch_size: int = 64",
                  "train_freq: int = 1", "gradient_steps: int = 1", "learning_starts: int = 1000",
                  "ent_coef: str | float = 'auto'", "reward_energy_weight: float | None = None"):
        assert field in out.stdout
    assert out.stdout.count("rl-zoo3") >= 8  # each of rl-zoo3's values says so beside it


def test_config_refuses_a_zero_update_ratio_and_other_bad_values():
    for options, named in [({"gradient_steps": 0}, "gradient_steps must be an integer >= 1, or -1"),
                           ({"gradient_steps": -2}, "gradient_steps"), ({"train_freq": 0}, "train_freq"),
                           ({"buffer_size": 0}, "buffer_size"), ({"ent_coef": "automatic"}, "ent_coef"),
                           ({"ent_coef": -0.1}, "ent_coef"), ({"learning_starts": -1}, "learning_starts"),
                           ({"tau": 0.0}, "tau"), ({"reward_energy_weight": -1.0}, "reward_energy_weight")]:
        with pytest.raises(ValueError, match=named):
            config_from_dict(SACConfig, options)
    assert config_from_dict(SACConfig, {"gradient_steps": -1, "ent_coef": "auto_0.1"}).learns_ent_coef


def test_the_cli_refuses_gradient_steps_0_in_one_line(tmp_path):
    out = _cli("run", "sac", "--budget", "smoke", "--out", str(tmp_path / "run"), "--option", "gradient_steps=0",
               cwd=tmp_path)
    assert "gradient_steps must be an integer >= 1, or -1" in _error_line(out)
    assert not (tmp_path / "run" / "curve.jsonl").exists()


def test_a_buffer_larger_than_memory_is_refused_before_it_is_allocated(tmp_path):
    """Named: the bytes it needs and the bytes there are; refused before any step is charged."""
    out = _cli("run", "sac", "--budget", "1e9", "--out", str(tmp_path / "run"),
               "--option", "buffer_size=10000000000", cwd=tmp_path)
    line = _error_line(out)
    assert out.returncode == 1 and "buffer_size=10000000000 needs 25.8 TB of memory (10,000,000,000 transitions " \
        "of 516 bytes, and the 4 copies checkpoints hold)" in line and "GB is available: lower buffer_size to at " \
        "most" in line
    assert not (tmp_path / "run" / "curve.jsonl").exists() and not (tmp_path / "run" / "checkpoint.npz").exists()
    # the line's advice taken in the same folder: refused, saying that this folder's run failed
    again = _cli("run", "sac", "--budget", "1e9", "--out", str(tmp_path / "run"), "--option", "buffer_size=1000",
                 cwd=tmp_path)
    assert "holds a different run (see its run.json); choose another folder, or remove this one: its run failed" \
        in _error_line(again)


def test_the_memory_check_counts_sb3s_arrays_and_the_checkpoints_copies():
    import gymnasium as gym

    obs, act = gym.spaces.Box(-1, 1, (53,), np.float32), gym.spaces.Box(-1, 1, (20,), np.float32)
    per = buffer.transition_bytes(obs, act)
    assert per == 2 * 53 * 4 + 20 * 4 + 3 * 4  # SB3's ReplayBuffer: obs, next obs, action, reward, done, timeout
    buffer.check_memory(1000, per, 1000, available=1000 * per * (1 + buffer.CHECKPOINT_COPIES))  # fits exactly
    with pytest.raises(ValueError, match=r"needs 2.6 MB of memory .* but 2.6 MB is available: lower buffer_size "
                                         r"to at most 999"):
        buffer.check_memory(1000, per, 1000, available=1000 * per * (1 + buffer.CHECKPOINT_COPIES) - 1)
    assert buffer.capacity(1_000_000, 3601, 2) == 3602 and buffer.capacity(100, 3600, 1) == 100
    # and a checkpoint it could not read back (checkpoint.npz's limit) is refused before the run starts
    from optimizers.common import CHECKPOINT_NPZ_LIMIT

    buffer.check_checkpoint_size(1_000_000, per, 1_000_000, CHECKPOINT_NPZ_LIMIT)  # rl-zoo3's buffer fits
    with pytest.raises(ValueError, match=r"buffer_size=10000000 makes a checkpoint of 5.2 GB \(10,000,000 "
                                         r"transitions of 516 bytes\), over the 4.3 GB a checkpoint is read back: "
                                         r"lower buffer_size to at most 8,193,524"):
        buffer.check_checkpoint_size(10_000_000, per, 10_000_000, CHECKPOINT_NPZ_LIMIT)


@pytest.mark.slow
def test_a_checkpoint_of_another_run_is_refused_in_one_line_and_kept(tmp_path, monkeypatch):
    """A PPO run's checkpoint, and a SAC state of other networks signed into this run's
    checkpoint: each ends in one line, the checkpoint and the curve left as they were."""
    ppo = harness.run("ppo", PROBLEM, Budget(20.0), seed=0, run_dir=tmp_path / "ppo",
                      options={"n_envs": 1, "n_steps": 64, "batch_size": 32, "n_epochs": 1, "n_evaluations": 1})
    assert ppo.status == "done"
    # only its checkpoint's state of other networks is used: its first checkpoint (10 s) is enough
    other = harness.run("sac", PROBLEM, Budget(20.0), seed=0, run_dir=tmp_path / "other",
                        options={**SMOKE, "net_arch": (16,)})
    assert other.status == "done"
    sac = tmp_path / "sac"
    save = HarnessTrainingContext.save_checkpoint

    class Stop(BaseException):
        pass

    def save_then_stop(ctx, state):
        save(ctx, state)
        if ctx.sim_seconds_used > 25:  # after the first evaluation, at 20 s: a curve to keep
            raise Stop

    monkeypatch.setattr(HarnessTrainingContext, "save_checkpoint", save_then_stop)
    with pytest.raises(Stop):
        harness.run("sac", PROBLEM, BUDGET, seed=0, run_dir=sac, options=SMOKE)
    monkeypatch.setattr(HarnessTrainingContext, "save_checkpoint", save)
    ckpt = sac / "checkpoint.npz"
    own, curve = ckpt.read_bytes(), (sac / "curve.jsonl").read_bytes()

    def refused(match: str) -> None:
        before = ckpt.read_bytes() if ckpt.exists() else None
        with pytest.raises((ValueError, harness.RunFailed), match=match) as e:
            harness.run("sac", PROBLEM, BUDGET, seed=0, run_dir=sac, options=SMOKE)
        assert "\n" not in str(e.value)
        assert (ckpt.read_bytes() if ckpt.exists() else None) == before
        assert (sac / "curve.jsonl").read_bytes() == curve

    ckpt.write_bytes((tmp_path / "ppo" / "checkpoint.pkl").read_bytes())  # a pickle, signed by this user
    refused(r"checkpoint .*checkpoint.npz is not a plain state \(not a zip archive")
    ckpt.unlink()
    (sac / "checkpoint.pkl").write_bytes((tmp_path / "ppo" / "checkpoint.pkl").read_bytes())
    refused(r"checkpoint.pkl is a pickle, and sac's checkpoints are plain data \(checkpoint.npz\)")
    (sac / "checkpoint.pkl").unlink()
    ckpt.write_bytes((tmp_path / "other" / "checkpoint.npz").read_bytes())
    refused("is of another run")
    # a state of other networks, in a checkpoint signed by this user for this very run
    state = harness._load_checkpoint(tmp_path / "other" / "checkpoint.npz", plain=True)["trainer"]["sac"]
    ckpt.write_bytes(own)
    saved = harness._load_checkpoint(ckpt, plain=True)
    saved["trainer"]["sac"] = state
    harness._save_checkpoint(ckpt, {k: v for k, v in saved.items() if k != "version"}, plain=True)
    refused(r"does not hold a state of this SAC run \(.*\); delete it to restart the run")
    # ... and one whose trainer state lacks what a resumed run needs
    saved["trainer"] = {"episodes": saved["trainer"]["episodes"]}
    harness._save_checkpoint(ckpt, {k: v for k, v in saved.items() if k != "version"}, plain=True)
    refused(r"does not hold a state of this SAC run \(it lacks \['last_evaluated_at', .*'total_timesteps'\]\)")
