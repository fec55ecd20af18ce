"""PPO through the harness, for real (PyBullet, SB3, subprocess vector envs), on a tiny budget:
it stops by itself within its budget (never charging more), logs a curve, saves a best that
replays to its logged fitness, and gives one result for one seed."""

from __future__ import annotations

import io
import json
import os
import platform
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import stable_baselines3
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv

from optimizers.common.running import runner as harness
from optimizers.common import Budget, PluginError, Problem, load_controller, rollout
from optimizers.common.contract.controllers import controller_kind
from optimizers.common.contract.charging import ChargedVecEnv
from optimizers.ppo import KIND, PPOConfig, PPOTrainer, SB3PolicyController
from optimizers.ppo.compiled_update import SB3_VERSION, CompiledUpdatePPO, cpp_compiler, gradient_step

ROOT = Path(__file__).resolve().parents[1]
NEEDS_COMPILER = pytest.mark.skipif(cpp_compiler() is None, reason="compile_update needs a C++ compiler: apt-get install g++")
PROBLEM = Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5})
BUDGET = Budget(60.0)
TINY = {**PPOTrainer.SMOKE_OPTIONS, "n_evaluations": 10}
EVALUATION = PROBLEM.episode_seconds  # simulated s charged by one evaluation of the policy
VECTOR_STEP = TINY["n_envs"] / PROBLEM.control_hz  # simulated s charged by one step of the vector env


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The same seed twice."""
    root = tmp_path_factory.mktemp("ppo")
    return [harness.run("ppo", PROBLEM, BUDGET, seed=0, run_dir=root / f"run{i}", options=TINY) for i in (1, 2)]


def curve(run) -> list[dict]:
    return harness.load_curve(run.run_dir)


@pytest.mark.slow
def test_stops_within_its_budget(runs):
    used = runs[0].sim_seconds_used
    assert used <= BUDGET.sim_seconds
    assert used > BUDGET.sim_seconds - VECTOR_STEP  # and spends it: no further vector step would fit
    # It stopped by itself (the harness's BudgetSpent would have cut the final evaluation short).
    assert curve(runs[0])[-1]["sim_seconds"] == used


def test_logs_a_curve_point_every_tenth_of_the_budget(runs):
    points = curve(runs[0])
    assert len(points) in (10, 11)  # one per 1/10 of the budget, maybe one more at the very end
    seconds = [p["sim_seconds"] for p in points]
    assert seconds == sorted(seconds)
    # each evaluation starts at a tenth of the budget and is charged (one trial) before it is logged
    np.testing.assert_allclose(seconds[:9], np.arange(1, 10) * BUDGET.sim_seconds / 10 + EVALUATION,
                               atol=VECTOR_STEP)
    for i, p in enumerate(points):  # the budget is the training steps plus the evaluations, nothing else
        assert p["sim_seconds"] == pytest.approx(p["timesteps"] / PROBLEM.control_hz + (i + 1) * EVALUATION)
    assert runs[0].best_fitness == max(p["batch_best"] for p in points)


def test_best_json_replays_to_the_logged_fitness(runs):
    run_dir = runs[0].run_dir
    doc = json.loads((run_dir / "best.json").read_text())
    assert doc["kind"] == KIND and doc["policy"] == "best_policy.pt" and doc["normalization"] == "best_normalization.npz"
    assert doc["sb3_model"] == "best_model.zip" and doc["sb3_vecnormalize"] == "best_vecnormalize.pkl"  # for PPO.load
    controller, problem = load_controller(run_dir / "best.json")
    assert isinstance(controller, SB3PolicyController) and problem == PROBLEM
    env = problem.make_env()
    try:
        replayed = rollout(env, controller, problem)
    finally:
        env.close()
    assert replayed.fitness == doc["result"]["fitness"] == runs[0].best_fitness
    assert replayed.to_dict() == doc["result"]


def test_the_final_evaluation_of_a_policy_runs_on_the_pool_to_the_serial_numbers(runs):
    """A PPO best's final evaluation (the robustness suite's trials) goes to the process pool,
    in parallel, and gives what one process gives, bit for bit."""
    from optimizers.common.running.comparison import _travels, final_evaluation
    from optimizers.common.trials.evaluation import ProcessEvaluator

    run_dir = runs[0].run_dir
    assert _travels(load_controller(run_dir / "best.json")[0])
    serial = final_evaluation(run_dir, PROBLEM, suite_episodes=2)
    with ProcessEvaluator(PROBLEM, 2) as pool:
        sent, run = [], pool._run
        pool._run = lambda trials: sent.append(len(trials)) or run(trials)  # noqa: E731 (what the pool was given)
        parallel = final_evaluation(run_dir, PROBLEM, suite_episodes=2, evaluator=pool)
    assert sum(sent) == parallel["episodes"] + sum(c["episodes"] for c in parallel["suite"].values())
    assert parallel == serial
    assert serial["fitness"] == runs[0].best_fitness


def test_same_seed_gives_an_identical_result(runs):
    a, b = runs
    assert [p["batch_best"] for p in curve(a)] == [p["batch_best"] for p in curve(b)]
    assert a.best == b.best and a.sim_seconds_used == b.sim_seconds_used
    params = [PPO.load(r.run_dir / "best_model.zip", device="cpu").policy.state_dict() for r in runs]
    assert all(torch.equal(params[0][k], params[1][k]) for k in params[0])


def test_one_env_runs_in_process(tmp_path, monkeypatch):
    budget = Budget(5.01)  # not a whole number of steps: the last one that fits is at 5.0 s
    ctx = harness.HarnessTrainingContext(harness.RunSpec("ppo", PROBLEM, budget, 0), tmp_path,
                                         harness.BudgetMeter(budget))
    made = []
    make_vec_env = ctx.make_vec_env
    monkeypatch.setattr(ctx, "make_vec_env", lambda n, reward=None: made.append(make_vec_env(n, reward)) or made[-1])
    trainer = PPOTrainer(PPOConfig(n_envs=1, n_steps=16, batch_size=16, n_epochs=1, n_evaluations=2), PROBLEM, 0)
    trainer.train(ctx)  # called directly: a BudgetSpent from the charged env would fail this test
    [vec] = made
    assert isinstance(vec, ChargedVecEnv) and isinstance(vec.venv, DummyVecEnv) and vec.num_envs == 1
    assert ctx.meter.used <= budget.sim_seconds  # and no further step and evaluation would have fitted:
    assert ctx.meter.used + 1 / PROBLEM.control_hz + EVALUATION > budget.sim_seconds
    assert len(ctx.curve) in (1, 2) and (tmp_path / "best.json").exists()


def test_reward_energy_weight_changes_the_training_reward_and_nothing_else(tmp_path):
    """PPO's surrogate (docs/fairness.md): its training envs pay ``progress - w x energy`` with the
    option's w, step for step the same bodies, distances, energies and efficiencies as the problem's
    own env; the run's problem, and so its evaluations and final evaluation, stay the comparison's."""
    budget = Budget(60.0)
    ctx = harness.HarnessTrainingContext(harness.RunSpec("ppo", PROBLEM, budget, 0), tmp_path, harness.BudgetMeter(budget))
    tuned, own = ctx.make_vec_env(1, {"energy_weight": 0.5}), ctx.make_vec_env(1)
    try:
        tuned.reset(), own.reset()
        action = np.full((1, 20), 0.7, dtype=np.float32)
        for _ in range(40):
            (_, r_tuned, _, [i_tuned]), (_, r_own, _, [i_own]) = tuned.step(action), own.step(action)
            for key in ("distance", "energy", "efficiency", "step_energy", "reward_progress"):
                assert i_tuned[key] == i_own[key]
            assert i_tuned["reward_energy"] == -0.5 * i_tuned["step_energy"]
            assert i_own["reward_energy"] == -1e-4 * i_own["step_energy"]
            assert r_tuned[0] == np.float32(i_tuned["reward_progress"] + i_tuned["reward_energy"])
        assert i_tuned["step_energy"] > 0
    finally:
        tuned.close(), own.close()
    assert ctx.problem == PROBLEM
    with pytest.raises(PluginError, match="would change the problem itself"):
        ctx.make_vec_env(1, {"friction": 0.5})
    doc = harness.plan(harness.RunSpec("ppo", PROBLEM, budget, 0, None, {"reward_energy_weight": 2e-4})).doc
    assert doc["config"]["reward_energy_weight"] == 2e-4 and doc["problem"] == PROBLEM.to_dict()
    assert "reward_energy_weight" not in harness.plan(harness.RunSpec("ppo", PROBLEM, budget, 0)).doc["config"]
    with pytest.raises(ValueError, match="reward_energy_weight must be"):
        PPOConfig(reward_energy_weight=-1e-4)
    # a whole run with it: trained on its reward, judged on the problem's fitness and recorded so
    run = harness.run("ppo", PROBLEM, BUDGET, seed=0, run_dir=tmp_path / "run",
                      options={**TINY, "reward_energy_weight": 0.5})
    assert run.status == "done" and run.sim_seconds_used <= BUDGET.sim_seconds
    assert json.loads((run.run_dir / "run.json").read_text())["config"]["reward_energy_weight"] == 0.5
    best = json.loads((run.run_dir / "best.json").read_text())
    assert Problem.from_dict(best["problem"]) == PROBLEM


def test_loader_is_registered_and_refuses_missing_files(tmp_path):
    assert controller_kind(KIND).__module__ == "optimizers.ppo.policy"
    doc = {"schema_version": 2, "kind": KIND, "problem": PROBLEM.to_dict(), "policy": "best_policy.pt",
           "architecture": {"net_arch": [64, 64], "activation": "tanh"}, "normalization": None}
    (tmp_path / "best.json").write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="best_policy.pt is missing"):
        load_controller(tmp_path / "best.json")
    (tmp_path / "best.json").write_text(json.dumps({**doc, "policy": "../best_policy.pt"}))
    with pytest.raises(ValueError, match="must be a plain file name"):
        load_controller(tmp_path / "best.json")
    old = {"schema_version": 1, "kind": KIND, "problem": PROBLEM.to_dict(), "model": "best_model.zip"}
    (tmp_path / "best.json").write_text(json.dumps(old))
    with pytest.raises(ValueError, match="names only SB3's pickled files"):
        load_controller(tmp_path / "best.json")


def test_tensorboard_without_the_package_is_a_clear_error(tmp_path):
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        pass
    else:
        pytest.skip("tensorboard is installed: nothing to refuse")
    ctx = harness.HarnessTrainingContext(harness.RunSpec("ppo", PROBLEM, Budget(5.0), 0), tmp_path,
                                         harness.BudgetMeter(Budget(5.0)))
    trainer = PPOTrainer(PPOConfig(tensorboard_log=str(tmp_path / "tb")), PROBLEM, 0)
    with pytest.raises(ImportError, match="tensorboard"):
        trainer.train(ctx)
    assert ctx.meter.used == 0.0


def test_config_checks_its_values():
    with pytest.raises(ValueError, match="n_envs"):
        PPOConfig(n_envs=0)
    with pytest.raises(ValueError, match="gamma"):
        PPOConfig(gamma=1.5)
    with pytest.raises(ValueError, match="compile_kernels must be one of 'portable', 'native'; got 'avx512'"):
        PPOConfig(compile_kernels="avx512")
    with pytest.raises(ValueError, match="set compile_update=true too"):
        PPOConfig(compile_kernels="native")


COMPILED = PPOTrainer.PRESETS["compiled"]


def test_compile_update_without_a_compiler_is_a_clear_error(tmp_path, monkeypatch):
    monkeypatch.setenv("CXX", "no-such-c++-compiler")
    with pytest.raises(harness.RunFailed, match=r"compile_update=true needs a C\+\+ compiler .*apt-get install g\+\+"):
        harness.run("ppo", PROBLEM, BUDGET, seed=0, run_dir=tmp_path / "run", options={**TINY, **COMPILED})
    assert json.loads((tmp_path / "run" / "result.json").read_text())["status"] == "failed"
    assert "curve.jsonl" not in {f.name for f in (tmp_path / "run").iterdir()}  # refused before any step
    assert not PPOConfig().compile_update  # off by default: no compiler needed
    with pytest.raises(ValueError, match="compile_update=true takes Adam's step itself.*set fused_adam=false"):
        PPOConfig(compile_update=True)  # fused_adam defaults to true: the compiled step is not fused Adam


class _EagerCopy(CompiledUpdatePPO):
    """The copied loop with its gradient step run eagerly: what it computes, without the compiler."""

    def gradient_step(self):
        return gradient_step


def test_the_compiled_update_is_sb3s_own_loop_and_adam():
    """``CompiledUpdatePPO.train`` copies SB3's ``PPO.train``, with the gradient, the clipping and
    Adam's step written out: run eagerly, it ends at SB3's own weights (with Adam's loop, what
    ``fused_adam=false`` builds), Adam state and logged statistics bit for bit, through minibatches
    of 21, 21, 21 and 1 sample (the last one's advantages not normalised), and through a save and
    a load between updates (Adam's state from the file). A newer SB3 or torch whose loop, Adam or
    clipping changed fails here."""
    assert stable_baselines3.__version__ == SB3_VERSION
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    states = []
    try:
        for cls in (PPO, _EagerCopy):
            env = DummyVecEnv([lambda: gym.make("HumanoidCrawl-v0", max_episode_steps=60)] * 2)
            model = cls("MlpPolicy", env, n_steps=32, batch_size=21, n_epochs=2, seed=3, device="cpu", ent_coef=0.01,
                        policy_kwargs={"optimizer_kwargs": {"eps": 1e-5}})
            model.learn(128)  # two updates
            saved = io.BytesIO()
            model.save(saved)
            saved.seek(0)
            model = cls.load(saved, env=env, device="cpu")
            model.learn(64, reset_num_timesteps=False)  # a third, from the file's Adam state
            states.append((model.policy.state_dict(), model.policy.optimizer.state_dict()["state"],
                           dict(model.logger.name_to_value)))
            env.close()
    finally:
        torch.set_num_threads(threads)
    (policy, adam, logged), (copied_policy, copied_adam, copied_logged) = states
    assert all(torch.equal(policy[k], copied_policy[k]) for k in policy)
    assert all(torch.equal(adam[i][k], copied_adam[i][k]) for i in adam for k in adam[i])
    assert adam[0]["step"].item() == 3 * 2 * 4  # 3 updates of 2 epochs of 4 minibatches
    assert copied_logged == logged and "train/entropy_loss" in logged  # SB3's statistics, the same values


@pytest.mark.parametrize("kwargs", [{"target_kl": 0.01}, {"clip_range_vf": 0.2}, {"use_sde": True},
                                    {"policy_kwargs": {"optimizer_kwargs": {"fused": True}}},
                                    {"policy_kwargs": {"optimizer_kwargs": {"weight_decay": 0.1}}}],
                         ids=["target_kl", "clip_range_vf", "gSDE", "fused-adam", "weight-decay"])
def test_the_compiled_update_refuses_what_its_copy_does_not_compute(kwargs):
    env = DummyVecEnv([lambda: gym.make("HumanoidCrawl-v0", max_episode_steps=60)])
    try:
        with pytest.raises(ValueError, match="CompiledUpdatePPO"):
            CompiledUpdatePPO("MlpPolicy", env, n_steps=32, batch_size=16, device="cpu", **kwargs)
    finally:
        env.close()


def test_the_paper_budget_campaigns_ppo_runs_are_still_the_runs_its_command_plans():
    """Options added since (``compile_update``, ``compile_kernels``) are not in ``run.json`` at their
    defaults, so the committed runs are the very runs their command asks for, and it reuses them."""
    for seed in range(3):
        recorded = json.loads((ROOT / f"experiments/paper-budget/ppo-seed{seed}/run.json").read_text())
        spec = harness.RunSpec("ppo", Problem.from_dict(recorded["problem"]), Budget(recorded["budget_sim_seconds"]),
                               seed, None, recorded["options"])
        assert harness._identity(harness.plan(spec).doc) == harness._identity(recorded)
    on = harness.plan(harness.RunSpec("ppo", PROBLEM, BUDGET, 0, None, COMPILED)).doc
    assert on["config"]["compile_update"] is True and "compile_kernels" not in on["config"]
    native = harness.plan(harness.RunSpec("ppo", PROBLEM, BUDGET, 0, None, {**COMPILED, "compile_kernels": "native"}))
    assert native.doc["config"]["compile_kernels"] == "native"


RUN_SCRIPT = """
import json, sys
from optimizers import Budget, Problem, run
from optimizers.ppo import PPOTrainer
run("ppo", Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5}), Budget(float(sys.argv[2])), seed=4,
    run_dir=sys.argv[1], options={**PPOTrainer.SMOKE_OPTIONS, **json.loads(sys.argv[3])})
"""


@pytest.mark.slow
@pytest.mark.parametrize("options", [{}, pytest.param(COMPILED, marks=NEEDS_COMPILER)],
                         ids=["sb3-update", "compiled-update"])
def test_killed_run_resumes_to_the_uninterrupted_result(tmp_path, options):
    """Killed mid-run (process group, env workers too), a PPO run resumes from its last
    checkpoint, environments mid-episode, and ends with the uninterrupted run's curve and policy
    (with the compiled update too: the resumed process compiles its kernels again, so one seed
    gives one result across processes; this is that test for the compiled update)."""
    budget = "40"
    script = [sys.executable, "-c", RUN_SCRIPT]
    subprocess.run([*script, str(tmp_path / "whole"), budget, json.dumps(options)], check=True)
    proc = subprocess.Popen([*script, str(tmp_path / "cut"), budget, json.dumps(options)], start_new_session=True)

    def mid_episode_checkpoint() -> dict | None:
        """The run's checkpoint once it is past a quarter of the budget with episodes under way."""
        try:
            saved = harness._load_checkpoint(tmp_path / "cut" / "checkpoint.pkl")
        except (FileNotFoundError, ValueError):
            return None
        under_way = all(journal.actions for journal in saved["trainer"]["episodes"])
        return saved if saved["sim_seconds_used"] >= float(budget) / 4 and under_way else None

    deadline = time.time() + 120
    while time.time() < deadline and mid_episode_checkpoint() is None:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (tmp_path / "cut" / "result.json").exists(), "killed too late: the run had finished"
    saved = mid_episode_checkpoint()
    assert saved is not None and saved["sim_seconds_used"] < float(budget)
    subprocess.run([*script, str(tmp_path / "cut"), budget, json.dumps(options)], check=True)
    whole, resumed = (harness.load_curve(tmp_path / d) for d in ("whole", "cut"))
    without_wall = [[{k: v for k, v in p.items() if k != "wall_seconds"} for p in c] for c in (whole, resumed)]
    assert len(whole) >= 2 and without_wall[0] == without_wall[1]
    assert (tmp_path / "cut" / "best.json").read_text() == (tmp_path / "whole" / "best.json").read_text()
    params = [PPO.load(tmp_path / d / "best_model.zip", device="cpu").policy.state_dict() for d in ("whole", "cut")]
    assert all(torch.equal(params[0][k], params[1][k]) for k in params[0])
    # the resumed session went on from the checkpoint it loaded (the one read above, after the kill)
    sessions = harness.read_sessions(tmp_path / "cut" / harness.SESSIONS_FILE)
    assert [s["from_sim_seconds"] for s in sessions] == [0.0, saved["sim_seconds_used"]]


@pytest.mark.slow
@NEEDS_COMPILER
@pytest.mark.skipif(platform.machine() != "x86_64" or torch.backends.cpu.get_cpu_capability() != "AVX512",
                    reason="needs an x86-64 host with AVX-512, whose own kernels TorchInductor would build otherwise")
def test_a_compiled_runs_numbers_do_not_depend_on_the_vectors_the_host_has(tmp_path):
    """ppo:compiled's kernels are AVX2's, built for x86-64-v3, whatever the host's widest vectors
    are: a seed's run with torch told the host has AVX2 at most (ATEN_CPU_CAPABILITY=avx2: the
    kernels TorchInductor would build for an AVX2 CPU) ends at the very numbers of the run on the
    host's own AVX-512. The AVX2 run compiles into a cache of its own, since TorchInductor's disk
    cache does not key its kernels by that variable; the host's run uses the host's cache, which
    only runs on the host's own vectors fill (the suite's other compiled runs of this problem
    among them). (With TorchInductor's own kernels, compile_kernels="native", the two runs end
    apart.)"""
    host = {k: v for k, v in os.environ.items() if k != "ATEN_CPU_CAPABILITY"}
    for name, env in (("own", host), ("avx2", {**host, "ATEN_CPU_CAPABILITY": "avx2",
                                               "TORCHINDUCTOR_CACHE_DIR": str(tmp_path / "inductor-avx2")})):
        subprocess.run([sys.executable, "-c", RUN_SCRIPT, str(tmp_path / name), "20", json.dumps(COMPILED)],
                       check=True, env=env)
    curves = [[{k: v for k, v in p.items() if k != "wall_seconds"} for p in harness.load_curve(tmp_path / d)]
              for d in ("own", "avx2")]
    assert len(curves[0]) >= 2 and curves[0] == curves[1]
    assert (tmp_path / "own" / "best.json").read_text() == (tmp_path / "avx2" / "best.json").read_text()
    params = [PPO.load(tmp_path / d / "best_model.zip", device="cpu").policy.state_dict() for d in ("own", "avx2")]
    assert all(torch.equal(params[0][k], params[1][k]) for k in params[0])


def test_an_episode_journal_brings_a_fresh_env_to_the_same_state():
    from optimizers.common.contract.charging import JournaledEnv

    noisy = Problem(episode_seconds=1.0, env_kwargs={"start_time": 0.5, "reset_noise_scale": 1e-3})
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (120, 20)).astype(np.float32)
    original, copy = JournaledEnv(noisy.make_env()), JournaledEnv(noisy.make_env())
    try:
        original.reset(seed=3)
        for a in actions[:60]:  # one whole 60-step episode, then an unseeded reset: drawn from the env's generator
            original.step(a)
        original.reset()
        for a in actions[60:77]:
            original.step(a)
        copy.reset(seed=99)  # a different history, replaced by the journal's
        copy.restore(original.journal())
        for a in actions[77:]:
            out_a, out_b = original.step(a), copy.step(a)
            np.testing.assert_array_equal(out_a[0], out_b[0])
            assert out_a[1:4] == out_b[1:4]
        assert out_a[3]  # both reached the time limit at the same step
    finally:
        original.close()
        copy.close()


def test_save_best_keeps_the_files_of_the_best_result_and_puts_them_in_the_checkpoint(tmp_path):
    from optimizers.common import EpisodeResult

    ctx = harness.HarnessTrainingContext(harness.RunSpec("ppo", PROBLEM, BUDGET, 0), tmp_path,
                                         harness.BudgetMeter(BUDGET))
    result = lambda fitness, terminated=False: EpisodeResult(fitness, 1.0, 1.0, fitness, 2.0, terminated)  # noqa: E731
    with pytest.raises(PluginError, match="no loader is registered for controller kind 'k'"):
        ctx.save_best("k", {"model": "m.bin"}, result(-0.5), {"m.bin": b"first"})
    assert ctx.save_best(KIND, {"model": "m.bin"}, result(-0.5), {"m.bin": b"first"})
    assert not ctx.save_best(KIND, {"model": "m.bin"}, result(0.0, terminated=True), {"m.bin": b"blown up"})
    assert not ctx.save_best(KIND, {"model": "m.bin"}, result(-0.7), {"m.bin": b"worse"})
    assert (tmp_path / "m.bin").read_bytes() == b"first"
    assert json.loads((tmp_path / "best.json").read_text())["result"]["fitness"] == -0.5
    with pytest.raises(PluginError, match="plain file name"):
        ctx.save_best(KIND, {}, result(1.0), {"../outside.bin": b""})
    ctx.save_checkpoint({"anything": 1})
    (tmp_path / "m.bin").write_bytes(b"written after the checkpoint by a killed run")
    resumed = harness.HarnessTrainingContext(harness.RunSpec("ppo", PROBLEM, BUDGET, 0), tmp_path,
                                             harness.BudgetMeter(BUDGET),
                                             harness._load_checkpoint(tmp_path / "checkpoint.pkl"))
    assert (tmp_path / "m.bin").read_bytes() == b"first" and resumed.load_checkpoint() == {"anything": 1}


def test_the_modules_former_paths_still_import():
    """``optimizers.ppo:PPOTrainer`` is the entry point every PPO best.json and run records, and the
    class path its checkpoints must match to resume; ``optimizers.ppo_update`` is the former name
    of the compiled update, the very module (so that a name patched on one is patched on both)."""
    import importlib

    import optimizers.ppo_update
    from optimizers import registry
    from optimizers.ppo import compiled_update

    assert f"{PPOTrainer.__module__}:{PPOTrainer.__qualname__}" == "optimizers.ppo:PPOTrainer" == registry.source("ppo")
    assert optimizers.ppo_update is compiled_update is importlib.import_module("optimizers.ppo_update")
    assert optimizers.ppo_update.CompiledUpdatePPO is CompiledUpdatePPO
