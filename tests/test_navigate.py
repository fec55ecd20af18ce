"""HumanoidCrawlNavigate-v0: the same body following a course of waypoints, on both engines."""

from __future__ import annotations

import math
import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest

import test_env_conventions
from humanoid_crawl_env import ENV_ID, NAVIGATE_ENV_ID
from humanoid_crawl_env.body_env import OBS_SIZE
from humanoid_crawl_env.course import MAX_COURSE_METRES
from humanoid_crawl_env.muscles import NUM_MUSCLES
from humanoid_crawl_env.navigate import HumanoidCrawlNavigateEnv

ENGINES = ["pybullet", "mujoco"]


def _classes(engine):
    if engine == "mujoco":
        pytest.importorskip("mujoco")
        from humanoid_crawl_env.navigate_mujoco import HumanoidCrawlNavigateMujocoEnv

        return HumanoidCrawlNavigateMujocoEnv
    return HumanoidCrawlNavigateEnv


@pytest.mark.parametrize("engine", ENGINES)
def test_passes_gymnasium_and_stable_baselines3_env_checkers(engine):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    cls = _classes(engine)
    envs = [cls(render_mode="rgb_array"), cls()]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(envs[0])
        sb3_check_env(envs[1])
    for env in envs:
        env.close()
    expected = ("infinity", "alternative render modes")  # as HumanoidCrawl-v0's (tests/test_env.py)
    assert [str(w.message) for w in caught if not any(e in str(w.message) for e in expected)] == []


BORROWED = ["test_seeded_resets_and_steps_are_data_equivalent_and_seeds_differ",
            "test_reset_after_close_reconnects_and_step_after_close_says_reset",
            "test_pickled_env_continues_identically"]


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("name", BORROWED)
def test_the_generic_env_tests_hold_for_the_navigation_env(name, engine, monkeypatch):
    """HumanoidCrawl-v0's own Gymnasium-convention tests (tests/test_env_conventions.py), on this env."""
    _classes(engine)
    real = gym.make
    monkeypatch.setattr(gym, "make", lambda env_id, *a, **kw: real(env_id, *a, **{"engine": engine, **kw}))
    monkeypatch.setattr(test_env_conventions, "ENV_ID", NAVIGATE_ENV_ID)
    getattr(test_env_conventions, name)()


def _legs(course):
    points = np.vstack((np.zeros(2), course))
    legs = np.diff(points, axis=0)
    return np.hypot(legs[:, 0], legs[:, 1]), np.arctan2(legs[:, 1], legs[:, 0])


def test_courses_are_drawn_per_seed_within_the_documented_bounds():
    env = gym.make(NAVIGATE_ENV_ID)
    courses = [env.reset(seed=seed)[1]["waypoints"] for seed in range(20)]
    again = env.reset(seed=3)[1]["waypoints"]
    env.close()
    np.testing.assert_array_equal(again, courses[3])
    assert len({c.tobytes() for c in courses}) == 20
    for course in courses:
        assert course.shape == (3, 2)
        lengths, directions = _legs(course)
        assert ((lengths >= 1.5) & (lengths <= 3.0)).all()
        turns = np.diff(np.concatenate(([0.0], directions)))
        turns = (turns + np.pi) % (2 * np.pi) - np.pi
        assert (np.abs(turns) <= math.radians(90) + 1e-12).all()
    assert max(abs(np.degrees(t)) for c in courses for t in np.diff(np.concatenate(([0.0], _legs(c)[1])))) > 45


@pytest.mark.parametrize("engine", ENGINES)
def test_the_world_of_a_seed_is_humanoid_crawls_and_the_target_is_in_the_body_frame(engine):
    _classes(engine)
    kwargs = {"engine": engine, "start_noise": [0.05, 0.1],  # the seed reaches the body too
              "heading_window": 0.0}  # info's heading the instant's, as the observation's frame is
    nav, body = gym.make(NAVIGATE_ENV_ID, **kwargs), gym.make(ENV_ID, **kwargs)
    obs, info = nav.reset(seed=7)
    body_obs, _ = body.reset(seed=7)
    np.testing.assert_array_equal(obs[:OBS_SIZE], body_obs)
    assert obs.shape == (OBS_SIZE + 2,)
    standing = info["waypoints"][0] - info["com"][:2]  # standing, facing +x: the body frame is the world's
    np.testing.assert_allclose(obs[-2:], standing, rtol=1e-6)
    action = np.full(20, 0.3, dtype=np.float32)
    for _ in range(150):
        obs, _, _, _, info = nav.step(action)
        body_obs, *_ = body.step(action)
    np.testing.assert_array_equal(obs[:OBS_SIZE], body_obs)
    offset = info["target"] - info["com"][:2]
    c, s = math.cos(info["heading"]), math.sin(info["heading"])  # the pelvis's heading now (tests/test_directed.py)
    assert abs(info["heading"]) > 0.05  # it has turned: the frames differ
    np.testing.assert_allclose(obs[-2:], (c * offset[0] + s * offset[1], -s * offset[0] + c * offset[1]), rtol=1e-5)
    nav.close()
    body.close()


@pytest.mark.parametrize("engine", ENGINES)
def test_a_course_reached_terminates_with_its_waypoints_path_and_energy_in_info(engine):
    """The limp body falls on its back, its centre of mass landing about 0.55 m behind where it
    stood: a course of one waypoint there is reached, and the episode ends."""
    _classes(engine)
    env = gym.make(NAVIGATE_ENV_ID, engine=engine, waypoints=[[-0.5, 0.0]], reach_radius=0.3, start_time=0.1)
    obs, info = env.reset(seed=0)
    assert info["waypoints_reached"] == 0 and not info["course_done"]
    rewards, progress, energy, terminated = [], [], [], False
    for step in range(120):
        obs, reward, terminated, truncated, info = env.step(np.zeros(20, dtype=np.float32))
        rewards.append(reward)
        progress.append(info["reward_progress"])
        energy.append(info["reward_energy"])
        if terminated:
            break
    env.close()
    assert terminated and not truncated and info["course_done"] and info["waypoints_reached"] == 1
    assert not info["diverged"] and info["target"] is None and (obs[-2:] == 0).all()
    assert np.allclose(rewards, np.add(progress, energy), rtol=0, atol=1e-12)
    assert sum(progress) > 0.0  # it closed on the waypoint
    assert info["path_length"] >= np.hypot(*(info["com"][:2] - info["start_point"])) - 1e-9
    assert info["energy"] == 0.0  # the zero action spends nothing


def test_the_time_limit_truncates_and_the_registered_one_is_a_minute():
    assert gym.spec(NAVIGATE_ENV_ID).max_episode_steps == 3600
    env = gym.make(NAVIGATE_ENV_ID, max_episode_steps=20)
    env.reset(seed=0)
    ends = [env.step(np.zeros(20, dtype=np.float32))[2:4] for _ in range(20)]
    env.close()
    assert ends[-1] == (False, True) and all(e == (False, False) for e in ends[:-1])


@pytest.mark.parametrize("waypoints, message", [
    ([[MAX_COURSE_METRES + 1.0, 0.0]], "out of reach: the course is 37.0 m long"),
    ([[20.0, 0.0], [0.0, 0.0]], "out of reach"),
    ([], r"a list of 1 to 100 \[x, y\] waypoints"),
    ([[1.0, 2.0, 3.0]], r"shape \(1, 3\)"),
    ([1.0, 2.0], "waypoint 0 is 1.0"),
    ("north", "waypoints must be a list"),
    ([[1.0, None]], r"waypoints must be a list .* waypoint 0 is \[1.0, None\]"),
    ([[1.0, 2.0], [3.0]], r"shape|a list of"),
    ([[1.0, float("nan")]], "finite numbers .* waypoint 0"),
])
def test_bad_waypoints_are_one_clear_line(waypoints, message):
    with pytest.raises(ValueError, match=message) as caught:
        gym.make(NAVIGATE_ENV_ID, waypoints=waypoints)
    assert "\n" not in str(caught.value)
    env = gym.make(NAVIGATE_ENV_ID)
    with pytest.raises(ValueError, match=message.replace("waypoints must", r"options\['waypoints'\] must")):
        env.reset(seed=0, options={"waypoints": waypoints})
    env.close()


@pytest.mark.parametrize("kwargs, message", [
    ({"course_waypoints": 0}, "course_waypoints must be an integer in 1..100"),
    ({"course_waypoints": 20}, r"course_waypoints x leg_metres\[1\] must be at most 36 m"),
    ({"leg_metres": [3.0, 1.5]}, r"leg_metres must be \[low, high\] with 0 < low <= high"),
    ({"max_turn_degrees": 200}, r"max_turn_degrees must be a number in \[0, 180\]"),
    ({"reach_radius": 0}, r"reach_radius must be a number in \(0, 5\]"),
    ({"friction": -1}, "friction must be"),  # the body's keywords are checked as HumanoidCrawl-v0's
])
def test_bad_course_keywords_are_one_clear_line(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gym.make(NAVIGATE_ENV_ID, **kwargs)


def test_a_given_course_is_followed_and_one_for_an_episode_replaces_it():
    env = gym.make(NAVIGATE_ENV_ID, waypoints=[[2.0, 0.0], [2.0, 2.0]])
    assert env.reset(seed=0)[1]["waypoints"].tolist() == [[2.0, 0.0], [2.0, 2.0]]
    assert env.reset(seed=0, options={"waypoints": [[0.0, -1.5]]})[1]["waypoints"].tolist() == [[0.0, -1.5]]
    assert env.unwrapped.course.tolist() == [[0.0, -1.5]]
    with pytest.raises(ValueError, match="reset options may only hold 'waypoints'"):
        env.reset(seed=0, options={"target": [1, 1]})
    env.close()
    clone = pickle.loads(pickle.dumps(env.unwrapped))
    assert clone.reset(seed=0)[1]["waypoints"].tolist() == [[2.0, 0.0], [2.0, 2.0]]
    clone.close()


def test_play_follows_the_course_as_step_does():
    env = gym.make(NAVIGATE_ENV_ID, start_time=0.5).unwrapped
    env.reset(seed=1)
    actions = 0.5 * np.sin(np.arange(120)[:, None] / 9.0 + np.arange(20))
    diverged, played = env.play(actions)
    env.reset(seed=1)
    for a in actions:
        *_, info = env.step(a)
    env.close()
    assert not diverged
    for key in ("time", "energy", "path_length", "target_distance", "waypoints_reached", "distance", "forwards"):
        assert played[key] == info[key]


def test_the_bench_times_the_navigation_step_beside_humanoid_crawls():
    out = subprocess.run([sys.executable, "-m", "humanoid_crawl_env.bench", "--seconds", "1", "--repeats", "1"],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    line = next(line for line in out.stdout.splitlines() if "Navigate-v0 env.step / HumanoidCrawl-v0 env.step" in line)
    assert float(line.split("env.step")[2].split()[0]) > 0


def test_the_muscle_body_navigates_and_scores_the_directed_objectives():
    """Issue 49's muscle body under the task: one excitation per muscle in, the target after the body's
    observation (muscle states included), the directed objectives over the metabolic energy."""
    pytest.importorskip("mujoco")
    env = gym.make(NAVIGATE_ENV_ID, engine="mujoco", actuation="muscle", waypoints=[[2.0, 0.0]])
    body = gym.make(ENV_ID, engine="mujoco", actuation="muscle")
    try:
        obs, info = env.reset(seed=0)
        assert env.action_space.shape == (NUM_MUSCLES,)
        assert obs.shape == (body.observation_space.shape[0] + 2,) == env.observation_space.shape
        for _ in range(150):  # 2.5 s: past the start time
            obs, _, terminated, _, info = env.step(np.full(NUM_MUSCLES, 0.2, dtype=np.float32))
            assert not terminated
        assert info["energy"] == info["metabolic_energy"] > 0 and info["mechanical_energy"] > 0
        assert info["start_heading"] is not None and math.isfinite(info["yaw_change"])
        assert all(info[k] >= 0 for k in ("forwards", "backwards", "turn_left", "turn_right"))
        assert info["target_distance"] > 0 and obs[-2:].tolist() != [0.0, 0.0]
    finally:
        env.close()
        body.close()
