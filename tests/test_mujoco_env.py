"""HumanoidCrawl-v0 on MuJoCo (engine="mujoco"): the PyBullet env's layout, reset, tally and
determinism, through gymnasium.make."""

from __future__ import annotations

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("mujoco", reason="mujoco is not installed (it is in the test install: pip install '.[test]')")

ENV_ID = "humanoid_crawl_env:HumanoidCrawl-v0"


def periodic(t: int) -> np.ndarray:
    return (0.6 * np.sin(2 * np.pi * t / 60 + np.arange(20))).astype(np.float32)


def run(env, steps: int, seed: int = 0):
    obs, info = env.reset(seed=seed)
    out = [(obs, 0.0, info)]
    for t in range(steps):
        obs, reward, terminated, truncated, info = env.step(periodic(t))
        out.append((obs, reward, info))
    return out


def test_the_mujoco_env_has_the_pybullet_envs_layout_and_reset():
    from humanoid_crawl_env.mujoco_env import HumanoidCrawlMujocoEnv

    mj, pb = gym.make(ENV_ID, engine="mujoco"), gym.make(ENV_ID)
    assert isinstance(mj.unwrapped, HumanoidCrawlMujocoEnv)
    assert mj.observation_space == pb.observation_space and mj.action_space == pb.action_space
    assert mj.unwrapped.dt == pb.unwrapped.dt and mj.spec.max_episode_steps == pb.spec.max_episode_steps
    (o1, i1), (o2, i2) = mj.reset(seed=3), pb.reset(seed=3)
    np.testing.assert_allclose(o1, o2, atol=1e-6)  # standing still: the same angles, pose and centre of mass
    assert set(i1) == set(i2)
    s1, s2 = mj.step(periodic(0)), pb.step(periodic(0))
    assert set(s1[4]) == set(s2[4]) and s1[0].dtype == s2[0].dtype == np.float32
    mj.close()
    pb.close()


def test_the_same_torques_cost_the_same_energy_in_both_engines():
    mj, pb = run(gym.make(ENV_ID, engine="mujoco"), 120), run(gym.make(ENV_ID), 120)
    assert [i["energy"] for _, _, i in mj] == [i["energy"] for _, _, i in pb]
    assert [i["time"] for _, _, i in mj] == [i["time"] for _, _, i in pb]


def test_one_seed_one_episode_bit_for_bit():
    a, b = run(gym.make(ENV_ID, engine="mujoco"), 90, seed=5), run(gym.make(ENV_ID, engine="mujoco"), 90, seed=5)
    for (o1, r1, i1), (o2, r2, i2) in zip(a, b):
        assert np.array_equal(o1, o2) and r1 == r2 and i1["distance"] == i2["distance"]
    env = gym.make(ENV_ID, engine="mujoco")
    again = run(env, 90, seed=5)
    assert np.array_equal(run(env, 90, seed=5)[-1][0], again[-1][0])  # a reset starts the world afresh


def test_start_noise_and_friction_range_draw_what_pybullet_draws():
    kw = {"start_noise": [0.05, 0.2], "friction_range": [0.5, 1.1]}
    mj, pb = gym.make(ENV_ID, engine="mujoco", **kw), gym.make(ENV_ID, **kw)
    (o1, _), (o2, _) = mj.reset(seed=11), pb.reset(seed=11)
    assert mj.unwrapped.scenario == pb.unwrapped.scenario
    np.testing.assert_allclose(o1[:40], o2[:40], atol=1e-6)  # the same nudged angles and velocities
    assert np.abs(o1[:20]).max() > 0.01


def test_play_gives_the_measures_of_the_same_steps():
    env = gym.make(ENV_ID, engine="mujoco").unwrapped
    stepped = run(env, 150)[-1][2]
    env.reset(seed=0)
    terminated, measures = env.play(np.array([periodic(t) for t in range(150)]))
    assert not terminated
    for key in ("time", "distance", "energy", "efficiency"):
        assert measures[key] == stepped[key], key


def test_what_the_mujoco_engine_does_not_have_yet_is_refused():
    with pytest.raises(ValueError, match="engine='mujoco' does not have render_mode='human' yet"):
        gym.make(ENV_ID, engine="mujoco", render_mode="human")
    with pytest.raises(ValueError, match=r"engine must be one of \('pybullet', 'mujoco'\)"):
        gym.make(ENV_ID, engine="ode")


def test_pickles_and_passes_gymnasiums_checker():
    from gymnasium.utils.env_checker import check_env

    env = gym.make(ENV_ID, engine="mujoco")
    copy = pickle.loads(pickle.dumps(env.unwrapped))
    assert type(copy) is type(env.unwrapped)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()
    env.reset(seed=0)  # a closed env reconnects on reset


def test_rgb_array_frames():
    import ctypes.util
    import os

    if os.environ.get("MUJOCO_GL") == "egl" and ctypes.util.find_library("EGL") is None:
        pytest.skip("MuJoCo renders headless through EGL, and libEGL is missing: apt-get install libegl1 "
                    "libegl-mesa0 libgl1-mesa-dri (.ci/run does)")
    env = gym.make(ENV_ID, engine="mujoco", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8 and frame.std() > 10
    env.close()


@pytest.mark.parametrize("actuation", ["torque", "muscle"])
def test_check_env_passes_as_a_user_calls_it_its_render_check_included(actuation):
    """Gymnasium's ``check_env(gym.make(...))``, without ``skip_render_check``: it makes an env
    for every mode ``metadata`` lists, so the twin lists only the one it has (issue 49's Done when)."""
    import ctypes.util
    import os

    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    if os.environ.get("MUJOCO_GL") == "egl" and ctypes.util.find_library("EGL") is None:
        pytest.skip("MuJoCo renders headless through EGL, and libEGL is missing: apt-get install libegl1 "
                    "libegl-mesa0 libgl1-mesa-dri (.ci/run does)")
    env = gym.make(ENV_ID, engine="mujoco", actuation=actuation)
    assert env.metadata["render_modes"] == ["rgb_array"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env)
        check_env(env.unwrapped)
        sb3_check_env(env, warn=True)
    env.close()
    with pytest.raises(ValueError, match="engine='mujoco' does not have render_mode='human' yet"):
        gym.make(ENV_ID, engine="mujoco", actuation=actuation, render_mode="human")


def test_slope_and_pushes_draw_and_measure_as_in_pybullet():
    """A slope: the same axes for the distance, the body lifted clear of it; pushes: the very
    same draws (times, directions) as PyBullet's for a seed, and they move the body."""
    kw = {"terrain": "slope", "slope_degrees": 5.0, "pushes": 60.0, "push_interval": 0.5, "start_time": 0.2}
    mj, pb = gym.make(ENV_ID, engine="mujoco", **kw), gym.make(ENV_ID, **kw)
    run(mj, 90, seed=2), run(pb, 90, seed=2)
    assert mj.unwrapped.scenario["pushes"] == pb.unwrapped.scenario["pushes"] != []
    np.testing.assert_allclose(mj.unwrapped._tally.axes, pb.unwrapped._tally.axes)
    unpushed = gym.make(ENV_ID, engine="mujoco", terrain="slope", slope_degrees=5.0, start_time=0.2)
    assert not np.allclose(run(unpushed, 90, seed=2)[-1][2]["com"], run(mj, 90, seed=2)[-1][2]["com"])
    # standing on the slope: the lowest capsule clears the ground, as on the flat plane
    mj.reset(seed=2)
    data, model = mj.unwrapped._data, mj.unwrapped._model
    assert data.ncon == 0 or all(data.contact[i].dist > -0.01 for i in range(data.ncon))


def test_rough_ground_is_pybullets_heights_as_a_heightfield():
    mj, pb = gym.make(ENV_ID, engine="mujoco", terrain="rough"), gym.make(ENV_ID, terrain="rough")
    mj.reset(seed=4), pb.reset(seed=4)
    ours, theirs = mj.unwrapped._ground, pb.unwrapped.humanoid.ground
    np.testing.assert_array_equal(ours.heights, theirs.heights)  # the same draws, in the same order
    # the very same surface: rays down at 200 points of the patch meet it at one height in both engines
    import mujoco
    import pybullet as p

    model, data = mj.unwrapped._model, mj.unwrapped._data
    rough_geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "rough")
    points = np.random.default_rng(0).uniform(-7.5, 7.5, (200, 2))
    points = points[np.abs(points).max(axis=1) > 0.8]  # away from the body standing at the origin
    geom = np.zeros(1, np.int32)
    for x, y in points:
        hit = p.rayTest([x, y, 1.0], [x, y, -1.0], physicsClientId=pb.unwrapped._client)[0]
        distance = mujoco.mj_ray(model, data, np.array([x, y, 1.0]), np.array([0.0, 0.0, -1.0]), None, 1, -1, geom)
        assert geom[0] == rough_geom and hit[0] == theirs.bodies[0]
        assert 1.0 - distance == pytest.approx(hit[3][2], abs=1e-5)  # float32 heights in MuJoCo
    data = mj.unwrapped._data
    assert all(data.contact[i].dist > -0.01 for i in range(data.ncon))  # lifted clear of the bumps
    other = gym.make(ENV_ID, engine="mujoco", terrain="rough")
    other.reset(seed=5)
    assert not np.array_equal(other.unwrapped._ground.heights, ours.heights)  # new ground per seed
    assert run(mj, 60, seed=4)[-1][2]["distance"] == run(gym.make(ENV_ID, engine="mujoco", terrain="rough"), 60,
                                                          seed=4)[-1][2]["distance"]


def _limp(seconds: float, **kw) -> dict:
    env = gym.make(ENV_ID, engine="mujoco", injury=True, max_episode_steps=10**6, **kw)
    env.reset(seed=0)
    for _ in range(int(seconds * 60)):
        *_, info = env.step(np.zeros(20, np.float32))
    env.close()
    return info


def test_the_injury_tally_in_mujoco():
    """The same two terms from MuJoCo's contacts: a limp fall strikes the head (15 N·s above
    1000 N here, 34 in PyBullet: MuJoCo's soft contact spreads the blow over more steps),
    lying still does no friction work, being shoved along the ground on the trunk does. (The
    PyBullet tests' scripted dive and sit-down are other motions in MuJoCo: its sit-down rolls
    over backwards and strikes the head, 70 N·s. A script tuned in one engine, like a gait, is
    not the same motion in the other.)"""
    from humanoid_crawl_env.injury import BACK_PRICE, HEAD_PRICE

    limp, still, longer = _limp(8.0), _limp(4.0), _limp(10.0)
    shoved = _limp(10.0, pushes=100.0, push_interval=1.0)
    assert limp["injury_head"] > 10.0
    assert longer["injury_back"] - still["injury_back"] < 1.0
    assert shoved["injury_back"] - still["injury_back"] > 50.0
    assert limp["injury"] == pytest.approx(HEAD_PRICE * limp["injury_head"] + BACK_PRICE * limp["injury_back"])
    assert isinstance(limp["injury_head"], float) and limp["safe_efficiency"] < limp["efficiency"]
    env = gym.make(ENV_ID, engine="mujoco", injury=True).unwrapped
    stepped = run(env, 240)[-1][2]
    env.reset(seed=0)
    _, played = env.play(np.array([periodic(t) for t in range(240)]))
    for key in ("injury", "injury_head", "injury_back", "safe_efficiency"):
        assert played[key] == stepped[key]


def test_open_loop_trials_batched_through_mujoco_rollout_measure_what_play_does():
    from humanoid_crawl_env.mujoco_twin import rollout_measures

    env = gym.make(ENV_ID, engine="mujoco", start_time=0.5).unwrapped
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.2, 1.2, (3, 90, 20))  # some beyond [-1, 1]: clipped alike
    played = []
    for a in actions:
        env.reset(seed=0)
        played.append(env.play(a)[1])
    env.reset(seed=0)
    for threads in (1, 2):
        batched = rollout_measures(env, actions, threads=threads)
        for p_, b in zip(played, batched):
            assert all(p_[k] == b[k] for k in ("time", "distance", "energy", "efficiency"))
    pushed = gym.make(ENV_ID, engine="mujoco", pushes=10.0).unwrapped
    pushed.reset(seed=0)
    with pytest.raises(ValueError, match="no pushes or injury"):
        rollout_measures(pushed, actions)


def test_the_bench_times_both_engines_and_the_batched_rollout():
    from optimizers.common.running.benchmark import engine_rates

    rates = engine_rates(trials=2, workers=2, repeats=1)
    assert set(rates) == {"PyBullet, process pool", "MuJoCo, process pool", "MuJoCo, mujoco.rollout, 2 threads"}
    assert all(rate > 0 for rate in rates.values())


def test_a_blow_up_ends_the_episode_with_a_reason_as_in_pybullet():
    env = gym.make(ENV_ID, engine="mujoco").unwrapped
    env.reset(seed=0)
    env._data.qvel[0] = np.nan
    _, reward, terminated, truncated, info = env.step(np.zeros(20))
    assert terminated and not truncated and "non-finite" in info["termination_reason"] and np.isfinite(reward)
    # the open-loop and closed-loop fast paths end on it as step does, with the energy spent
    env.reset(seed=0)
    env._data.qvel[0] = np.nan
    terminated, measures = env.play(np.zeros((5, 20)))
    assert terminated and measures["time"] == pytest.approx(env.dt)
    obs, _ = env.reset(seed=0)
    env._data.qvel[0] = np.nan
    terminated, measures = env.play_policy(lambda o, t: np.full(20, 0.5), 5, obs)
    assert terminated and measures["time"] == pytest.approx(env.dt) and measures["energy"] > 0


def test_self_collision_off_and_large_frames():
    touching = {}
    for self_collision in (True, False):
        env = gym.make(ENV_ID, engine="mujoco", self_collision=self_collision).unwrapped
        env.reset(seed=0)
        data, model = env._data, env._model
        touching[self_collision] = sum(1 for i in range(data.ncon)
                                       if model.geom_bodyid[data.contact[i].geom1] and model.geom_bodyid[data.contact[i].geom2])
    assert touching[True] > 0 and touching[False] == 0  # the forearms rest against the pelvis, unless off
    import ctypes.util
    import os

    if os.environ.get("MUJOCO_GL") == "egl" and ctypes.util.find_library("EGL") is None:
        pytest.skip("libEGL is missing: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri (.ci/run does)")
    big = gym.make(ENV_ID, engine="mujoco", render_mode="rgb_array", render_width=800, render_height=600)
    big.reset(seed=0)
    assert big.render().shape == (600, 800, 3)
    big.close()
