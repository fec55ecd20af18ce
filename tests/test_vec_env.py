"""Several environments per worker process (rl-zoo3's 8 PPO environments on 2 cores): every
observation, reward, done and info bit-identical to SB3's SubprocVecEnv of one process each,
episode ends and resets included, and PPO's whole result with it."""

from __future__ import annotations

import functools
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import SubprocVecEnv

from optimizers.common import Budget, Problem
from optimizers.common.running import runner as harness
from optimizers.common.trials.evaluation import process_start_method
from optimizers.common.trials.vec_env import GroupedSubprocVecEnv, split
from optimizers.ppo import PPOTrainer

# Episodes of 0.75 s (45 steps at 60 Hz): the 100 steps below end two in every env.
PROBLEM = Problem(episode_seconds=0.75, env_kwargs={"start_time": 0.5})


def _fns(n: int) -> list:
    return [functools.partial(harness._make_env, PROBLEM.to_dict()) for _ in range(n)]


def _play(vec, steps: int = 100) -> list:
    vec.seed(7)
    out = [vec.reset(), vec.reset_infos]
    rng = np.random.default_rng(0)
    for _ in range(steps):
        out.append(vec.step(rng.uniform(-1, 1, (vec.num_envs, 20)).astype(np.float32)))
        out.append(vec.reset_infos)
    out.append(vec.env_method("journal", indices=[2, 0]))
    out.append(vec.get_attr("start_time", indices=(i for i in (2, 1))))
    vec.set_attr("marker", "set", indices=[2, 0])
    out.append(vec.get_attr("marker", indices=[0, 2]))
    out.append([vec.has_attr("marker"), vec.has_attr("start_time"), vec.has_attr("no_such_attribute")])
    out.append(vec.env_is_wrapped(gym.wrappers.TimeLimit, indices=[1, 2]))
    vec.close()
    return out


def _same(a, b, where: str = "out") -> None:
    """Equal and of one type and dtype, all the way down (arrays compared bit for bit); a
    difference is reported with where it is (``out[5][3][0]['distance']``: the index path)."""
    assert type(a) is type(b), f"{where}: {type(a).__name__} against {type(b).__name__}"
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b), f"{where}: {a!r} against {b!r}"
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), f"{where}: keys {sorted(a)} against {sorted(b)}"
        for k in a:
            _same(a[k], b[k], f"{where}[{k!r}]")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), f"{where}: length {len(a)} against {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{where}[{i}]")
    elif hasattr(a, "__dataclass_fields__"):
        _same(vars(a), vars(b), where)
    else:
        assert a == b, f"{where}: {a!r} against {b!r}"


def test_three_envs_in_two_processes_step_as_three_processes():
    grouped = _play(GroupedSubprocVecEnv(_fns(3), processes=2, start_method=process_start_method()))
    own = _play(SubprocVecEnv(_fns(3), start_method=process_start_method()))
    _same(grouped, own)
    steps = grouped[2:202:2]
    dones = np.array([step[2] for step in steps])
    assert dones.sum(axis=0).tolist() == [2] * 3  # every env ended two episodes and reset
    assert steps[0][1].dtype == np.float64  # SubprocVecEnv's rewards (DummyVecEnv's are float32)
    assert all(grouped[3])  # after a step, each env's last reset info (not empty: the env's info at reset)


def test_envs_stepped_in_this_process_step_as_in_processes_of_their_own():
    """The trainer's process steps some environments itself while a worker steps the rest
    (the layout PPO trains on with more environments than cores): nothing they return changes."""
    own = _play(SubprocVecEnv(_fns(3), start_method=process_start_method()))
    for in_process, processes in ((2, 1), (1, 1), (3, 0)):
        vec = GroupedSubprocVecEnv(_fns(3), processes=processes, start_method=process_start_method(),
                                   in_process=in_process)
        assert len(vec.processes) == processes and [g is None for g, _ in vec.where].count(True) == in_process
        _same(_play(vec), own, f"{in_process} in this process, {processes} worker(s): out")


def test_bad_layouts_are_refused_with_the_accepted_values():
    with pytest.raises(ValueError, match=r"in_process must be an integer in 0..n_envs \(3\); got 4"):
        GroupedSubprocVecEnv(_fns(3), processes=1, in_process=4)
    with pytest.raises(ValueError, match=r"with all 3 environments in this process, processes must be 0; got 1"):
        GroupedSubprocVecEnv(_fns(3), processes=1, in_process=3)
    with pytest.raises(ValueError, match=r"processes must be an integer in 1..n_envs \(1\)"):
        GroupedSubprocVecEnv(_fns(3), processes=2, in_process=2)


def test_layout_gives_each_core_at_most_an_equal_share_and_the_trainer_one_of_them():
    assert harness.vec_env_layout(8, 2) == (4, 1)  # rl-zoo3's 8 on 2 cores: 4 here, 4 in one worker
    assert harness.vec_env_layout(8, 4) == (2, 3)
    assert harness.vec_env_layout(9, 2) == (4, 1)
    assert harness.vec_env_layout(8, 1) == (8, 0)
    assert harness.vec_env_layout(2, 2) == (0, 2)  # one a core: SubprocVecEnv's process each
    assert harness.vec_env_layout(3, 8) == (0, 3)


def test_a_trainer_lays_its_environments_out_on_the_share_of_the_cores_it_is_given(tmp_path):
    """A comparison's child that runs beside others (compare --concurrent-runs N) gives its
    trainer cores // N: on one core, rl-zoo3's 8 environments all step in the trainer's own
    process, no worker competing with the other run for its core."""
    budget = Budget(5.0)
    ctx = harness.HarnessTrainingContext(harness.RunSpec("ppo", PROBLEM, budget, 0), tmp_path, harness.BudgetMeter(budget))
    try:
        for share, layout in ((1, (8, 0)), (2, harness.vec_env_layout(8, 2)), (None, harness.vec_env_layout(
                8, harness.default_workers()))):
            harness.share_trainer_cores(share)
            vec = ctx.make_vec_env(8)
            try:
                assert (vec.venv.in_process, len(vec.venv.processes)) == layout
            finally:
                vec.close()
    finally:
        harness.share_trainer_cores(None)
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ValueError, match="trainer cores must be None or an integer >= 1"):
            harness.share_trainer_cores(bad)


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="reads the worker's /proc/PID/maps (Linux)")
def test_a_worker_runs_without_torch_or_stable_baselines3():
    """A worker loads only what its environments need (a PPO run's start-up waits for it): its
    memory maps, after it has built and stepped the harness's environments, hold no libtorch."""
    vec = GroupedSubprocVecEnv(_fns(2), processes=1, start_method=process_start_method(), in_process=1)
    try:
        vec.reset()
        vec.step(np.zeros((2, 20), dtype=np.float32))
        maps = Path(f"/proc/{vec.processes[0].pid}/maps").read_text()
        assert "pybullet" in maps  # the worker's own physics, so the maps are the right ones
        assert "libtorch" not in maps
    finally:
        vec.close()


class _Fails(gym.Wrapper):
    fail = False

    def step(self, action):
        if self.fail:
            raise RuntimeError("this environment fails")
        return self.env.step(action)


def test_an_env_failing_here_leaves_no_answer_in_the_workers_pipes():
    """The workers were sent their step before this process's environment raised: their
    answers are read then, so the next command gets its own answers, and close returns."""
    fns = [lambda: _Fails(harness._make_env(PROBLEM.to_dict())), *_fns(2)]
    vec = GroupedSubprocVecEnv(fns, processes=1, start_method=process_start_method(), in_process=1)
    vec.reset()
    vec.set_attr("fail", True, indices=[0])
    with pytest.raises(RuntimeError, match="this environment fails"):
        vec.step(np.zeros((3, 20), dtype=np.float32))
    journals = vec.env_method("journal", indices=[1, 2])
    assert [type(j).__name__ for j in journals] == ["EpisodeJournal"] * 2
    assert [len(j.actions) for j in journals] == [1, 1]  # the workers' envs did take that step
    vec.close()
    assert vec.closed


def test_images_come_back_in_env_order_as_from_one_process_each():
    noisy = PROBLEM.with_env_kwargs(start_noise=0.3)  # each env's seed its own start, so each its own picture
    fns = [functools.partial(noisy.make_env, render_mode="rgb_array") for _ in range(3)]
    images = []
    for vec in (GroupedSubprocVecEnv(fns, processes=2, start_method=process_start_method()),
                SubprocVecEnv(fns, start_method=process_start_method())):
        vec.seed(7)
        vec.reset()
        vec.step(np.full((3, 20), 0.5, dtype=np.float32))
        images.append(vec.get_images())
        vec.close()
    _same(images[0], images[1])
    assert [image.shape for image in images[0]] == [(240, 320, 3)] * 3
    assert not np.array_equal(images[0][0], images[0][1]) and not np.array_equal(images[0][1], images[0][2])


def test_split_is_consecutive_and_refuses_bad_counts():
    assert split(8, 2) == [[0, 1, 2, 3], [4, 5, 6, 7]]
    assert split(5, 2) == [[0, 1, 2], [3, 4]]
    assert split(3, 3) == [[0], [1], [2]]
    for bad in (0, 4, 1.5, True):
        with pytest.raises(ValueError, match=r"processes must be an integer in 1..n_envs \(3\)"):
            split(3, bad)


@pytest.mark.slow
def test_ppo_with_more_envs_than_cores_gives_the_result_of_one_process_each(tmp_path, monkeypatch):
    """rl-zoo3's shape on this machine: more environments than cores, several a process."""
    options = {**PPOTrainer.SMOKE_OPTIONS, "n_envs": 4, "n_steps": 16}
    budget = Budget(8.0)
    monkeypatch.setattr("optimizers.common.running.runner.default_workers", lambda: 2)  # 2 processes on any machine
    grouped = harness.run("ppo", PROBLEM, budget, seed=3, run_dir=tmp_path / "grouped", options=options)
    made = []
    monkeypatch.setattr("optimizers.common.trials.vec_env.GroupedSubprocVecEnv",
                        lambda fns, processes, start_method, in_process: made.append((in_process, processes))
                        or SubprocVecEnv(fns, start_method))
    own = harness.run("ppo", PROBLEM, budget, seed=3, run_dir=tmp_path / "own", options=options)
    # The harness's layout for 4 envs on 2 cores, which the first run stepped in: 2 in the
    # trainer's process, 2 in one worker. The second stepped them in SubprocVecEnv's 4 processes.
    assert made == [(2, 1)]
    points = [[{k: v for k, v in p.items() if k != "wall_seconds"} for p in harness.load_curve(r.run_dir)]
              for r in (grouped, own)]
    assert points[0] == points[1] and len(points[0]) >= 2
    assert grouped.best == own.best and grouped.sim_seconds_used == own.sim_seconds_used
