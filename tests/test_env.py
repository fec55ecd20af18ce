"""HumanoidCrawl-v0 through Gymnasium: registration, spaces, measures, reward, determinism."""

import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pybullet as p
import pytest

from conftest import periodic_action, rollout
from humanoid_crawl_env import ENV_ID, HumanoidCrawlEnv

STEPS_4S = 240  # 4 s at 60 Hz: past the 2 s start point


def test_make_by_module_path_needs_no_prior_import():
    code = ("import gymnasium as gym; e = gym.make('humanoid_crawl_env:HumanoidCrawl-v0'); "
            "o, _ = e.reset(seed=0); print(o.shape, e.spec.max_episode_steps)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split()[-2:] == ["(53,)", "1200"]


def test_spaces():
    env = gym.make(ENV_ID)
    assert env.action_space == gym.spaces.Box(-1, 1, (20,), np.float32)
    assert env.observation_space.shape == (53,) and env.observation_space.dtype == np.float32
    obs, _ = env.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == (53,)
    env.close()


def test_starts_standing_and_falling_does_not_end_the_episode():
    env = gym.make(ENV_ID)
    obs, info = env.reset(seed=0)
    assert info["com"][2] > 0.9  # m: standing
    np.testing.assert_allclose(obs[40:44], [0, 0, 0, 1], atol=1e-9)  # upright pelvis
    steps, truncated, terminated = 0, False, False
    while not (truncated or terminated):
        obs, _, terminated, truncated, info = env.step(np.zeros(20, np.float32))
        steps += 1
    assert (steps, terminated, truncated) == (1200, False, True)
    assert info["time"] == pytest.approx(20.0)
    assert info["com"][2] < 0.5  # m: with no torque it fell, and the episode went on
    env.close()


def test_zero_action_spends_no_energy(env):
    env.reset(seed=0)
    for _ in range(STEPS_4S):
        _, reward, _, _, info = env.step(np.zeros(20))
    assert info["energy"] == 0.0 and info["reward_energy"] == 0.0


def test_constant_action_spends_known_energy(env):
    env.reset(seed=0)
    for _ in range(STEPS_4S):
        _, _, _, _, info = env.step(np.full(20, -0.25))
    # 20 motors x 0.25 x 50 N·m for 4 s = 1000 N·m·s
    assert info["energy"] == pytest.approx(1000.0)
    assert info["efficiency"] == pytest.approx(info["distance"] / (1000.0 + 1000.0))


def test_out_of_range_actions_are_clipped(env):
    a = periodic_action(0) * 5
    env.reset(seed=0)
    big = [env.step(a)[0] for _ in range(30)]
    env.reset(seed=0)
    clipped = [env.step(np.clip(a, -1, 1))[0] for _ in range(30)]
    np.testing.assert_array_equal(big, clipped)


@pytest.mark.parametrize("action, message", [
    (np.zeros(19), r"Action dimension mismatch. Expected \(20,\), found \(19,\)"),
    (np.zeros((2, 20)), r"Action dimension mismatch. Expected \(20,\), found \(2, 20\): the action has one value per motor, 20 motors"),
    (np.array([np.nan] + [0.0] * 19), "finite.*waist_flexion"),
    (np.array([0.0] * 19 + [np.inf]), "finite.*right_ankle_dorsiflexion"),
    (np.ones(20, dtype=bool), "action must be numbers in \\[-1, 1\\].*got bool"),
])
def test_bad_actions_raise_value_error_naming_the_problem(env, action, message):
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(action)


@pytest.mark.parametrize("kwargs, message", [
    ({"control_hz": 70}, "must divide"),
    ({"friction": -1.0}, "friction"),
    ({"efficiency_k": 0.0}, "efficiency_k"),
    ({"render_mode": "ascii"}, "render_mode"),
    ({"physics_hz": 0}, "physics_hz"),
])
def test_bad_keywords_raise_value_error(kwargs, message):
    with pytest.raises(ValueError, match=message):
        HumanoidCrawlEnv(**kwargs)


def test_info_measures_and_reward_terms(env):
    _, rewards, infos = rollout(env, STEPS_4S)
    before = [i for i in infos if i["time"] < 2.0]
    assert all(i["distance"] == 0.0 and i["start_point"] is None for i in before)
    assert infos[-1]["start_point"] is not None
    for i in infos[1:]:
        assert i["reward_energy"] == pytest.approx(-1e-4 * i["step_energy"])
    final = infos[-1]
    assert final["distance"] > 0.0
    # summed over the episode, reward = distance - energy_weight x energy
    assert rewards.sum() == pytest.approx(final["distance"] - 1e-4 * final["energy"])
    start = final["start_point"]
    assert final["distance"] == pytest.approx(np.hypot(*(final["com"][:2] - start)))


def test_centre_of_mass_is_mass_weighted_over_all_links(env):
    env.reset(seed=0)
    for t in range(30):
        _, _, _, _, info = env.step(periodic_action(t))
    h, c = env.humanoid, env._client
    positions = [p.getBasePositionAndOrientation(h.body, physicsClientId=c)[0]]
    positions += [p.getLinkState(h.body, i, physicsClientId=c)[0] for i in range(20)]
    masses = [p.getDynamicsInfo(h.body, i, physicsClientId=c)[0] for i in range(-1, 20)]
    expected = np.average(np.array(positions), axis=0, weights=masses)
    np.testing.assert_allclose(info["com"], expected, rtol=1e-12)


def test_same_seed_same_actions_bit_identical_across_resets_and_envs(env):
    first = rollout(env, STEPS_4S)
    again = rollout(env, STEPS_4S)  # same env, after a reset
    other = HumanoidCrawlEnv()
    elsewhere = rollout(other, STEPS_4S)
    other.close()
    for run in (again, elsewhere):
        np.testing.assert_array_equal(first[0], run[0])
        np.testing.assert_array_equal(first[1], run[1])
        for a, b in zip(first[2], run[2]):
            assert a.keys() == b.keys()
            for key in a:
                np.testing.assert_array_equal(a[key], b[key])


def test_envs_in_one_process_are_independent():
    a, b = HumanoidCrawlEnv(), HumanoidCrawlEnv()
    a.reset(seed=0)
    b.reset(seed=0)
    for t in range(120):  # interleaved: b gets a different action, a the periodic one
        obs_a = a.step(periodic_action(t))[0]
        b.step(np.ones(20))
    alone = HumanoidCrawlEnv()
    alone.reset(seed=0)
    for t in range(120):
        obs_alone = alone.step(periodic_action(t))[0]
    np.testing.assert_array_equal(obs_a, obs_alone)
    for e in (a, b, alone):
        e.close()


def test_async_vector_env_matches_serial():
    vec = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="async")
    obs, _ = vec.reset(seed=[0, 0])
    for t in range(60):
        obs, rewards, *_ = vec.step(np.stack([periodic_action(t)] * 2))
    vec.close()
    env = gym.make(ENV_ID)
    env.reset(seed=0)
    for t in range(60):
        serial, reward, *_ = env.step(periodic_action(t))
    env.close()
    np.testing.assert_array_equal(obs[0], serial)
    np.testing.assert_array_equal(obs[1], serial)
    assert rewards[0] == reward


def test_friction_keyword_changes_the_ground(env):
    slippery = HumanoidCrawlEnv(friction=0.05)
    grippy = rollout(env, STEPS_4S)[2][-1]["com"]
    slid = rollout(slippery, STEPS_4S)[2][-1]["com"]
    slippery.close()
    assert np.linalg.norm(grippy - slid) > 0.05


def test_control_and_physics_rates_are_keywords():
    env = HumanoidCrawlEnv(physics_hz=480, control_hz=30)
    env.reset(seed=0)
    for _ in range(60):
        _, _, _, _, info = env.step(np.full(20, 0.5))
    assert info["time"] == pytest.approx(2.0)
    assert info["energy"] == pytest.approx(20 * 0.5 * 50.0 * 2.0)
    env.close()


def test_non_finite_physics_terminates_with_a_reason(env):
    env.reset(seed=0)
    p.resetBaseVelocity(env.humanoid.body, [np.nan, 0, 0], physicsClientId=env._client)
    _, reward, terminated, truncated, info = env.step(np.zeros(20))
    assert terminated and not truncated
    assert "non-finite" in info["termination_reason"]
    assert np.isfinite(reward)


def test_rgb_array_render_without_display():
    env = gym.make(ENV_ID, render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    for t in range(60):
        env.step(periodic_action(t))
    later = env.render()
    env.close()
    assert first.shape == (240, 320, 3) and first.dtype == np.uint8
    assert first.std() > 5  # a picture, not a blank
    assert np.abs(first.astype(int) - later).mean() > 1  # the body moved


def test_close_twice_and_pickle():
    original = HumanoidCrawlEnv(friction=0.3, joint_strength=80.0)
    clone = pickle.loads(pickle.dumps(original))
    assert clone.strength[0] == 80.0 and clone._friction == 0.3
    runs = [rollout(e, 90) for e in (original, clone)]  # the clone is the same env
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    for e in (original, clone):
        e.close()
        e.close()


def test_passes_gymnasium_env_checker():
    """check_env with its render check on rgb_array frames. Its loop over the other render
    modes would open the GUI, which needs a display: see the next test."""
    from gymnasium.utils.env_checker import check_env

    env = HumanoidCrawlEnv(render_mode="rgb_array")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    env.close()
    # Left: the unbounded observation warnings (velocities have no true bound, so the Box is
    # (-inf, inf) like Gymnasium's MuJoCo humanoid), and the note that without a spec the
    # GUI mode is not tried.
    expected = ("infinity", "alternative render modes")
    assert [str(w.message) for w in caught if not any(e in str(w.message) for e in expected)] == []


def test_human_render_mode_without_display_is_a_clear_error(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    if sys.platform in ("darwin", "win32"):
        pytest.skip("a display is always there")
    with pytest.raises(RuntimeError, match="needs a display.*rgb_array.*xvfb-run"):
        HumanoidCrawlEnv(render_mode="human")


def test_passes_stable_baselines3_env_checker():
    from stable_baselines3.common.env_checker import check_env

    env = HumanoidCrawlEnv()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, warn=True)
    env.close()
    assert [str(w.message) for w in caught] == []


def test_play_gives_the_measures_of_stepping_bit_for_bit(env):
    actions = np.stack([periodic_action(t) for t in range(240)]) * 1.5  # some beyond [-1, 1]
    env.reset(seed=0)
    for a in actions:
        info = env.step(a)[4]
    env.reset(seed=0)
    terminated, measures = env.play(actions)
    assert not terminated and measures["distance"] > 0.1
    for key in ("time", "distance", "energy", "efficiency", "com", "start_point"):
        np.testing.assert_array_equal(measures[key], info[key])
    with pytest.raises(ValueError, match=r"shape \(n, 20\)"):
        env.play(np.zeros(20))
