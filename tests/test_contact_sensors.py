"""The env's ``contact_sensors`` keyword, on both engines: six ground contacts appended to the
observation, the first 53 entries as without it, and a clear error for a bad value."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from conftest import periodic_action
from humanoid_crawl_env.env import CONTACT_GROUPS, OBS_SIZE

ENGINES = ["pybullet", pytest.param("mujoco", marks=pytest.mark.skipif(
    __import__("importlib").util.find_spec("mujoco") is None, reason="the MuJoCo twin needs the mujoco package"))]
ENV_ID = "humanoid_crawl_env:HumanoidCrawl-v0"
GROUP = {name: OBS_SIZE + i for i, name in enumerate(CONTACT_GROUPS)}


@pytest.mark.parametrize("engine", ENGINES)
def test_contacts_follow_the_body_from_standing_to_lying(engine):
    env = gym.make(ENV_ID, engine=engine, contact_sensors=True)
    obs, _ = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape == (OBS_SIZE + len(CONTACT_GROUPS),)
    assert not obs[OBS_SIZE:].any()  # 5 mm above the ground at reset
    for _ in range(10):
        obs, *_ = env.step(np.zeros(20))
    standing = obs
    for _ in range(290):  # no torque: the body folds to the ground
        obs, *_ = env.step(np.zeros(20))
    env.close()
    assert standing[GROUP["left_foot"]] == standing[GROUP["right_foot"]] == 1.0
    assert standing[GROUP["head"]] == standing[GROUP["back"]] == 0.0
    assert obs[GROUP["back"]] == 1.0 and obs[50] < 0.3
    assert set(np.unique(obs[OBS_SIZE:]).tolist()) <= {0.0, 1.0}


@pytest.mark.parametrize("engine", ENGINES)
def test_the_rest_of_the_observation_and_the_info_are_as_without_contacts(engine):
    runs = []
    for contacts in (False, True):
        env = gym.make(ENV_ID, engine=engine, contact_sensors=contacts)
        obs, _ = env.reset(seed=3)
        observations = [obs]
        for t in range(120):
            obs, reward, _, _, info = env.step(periodic_action(t))
            observations.append(obs)
        env.close()
        runs.append((np.array(observations), reward, info["efficiency"]))
    (plain, r0, e0), (sensed, r1, e1) = runs
    assert plain.shape[1] == OBS_SIZE
    assert np.array_equal(sensed[:, :OBS_SIZE], plain) and (r0, e0) == (r1, e1)
    assert sensed[:, OBS_SIZE:].any()


@pytest.mark.parametrize("value", ["yes", 1, None])
def test_a_bad_contact_sensors_value_is_one_clear_error(value):
    with pytest.raises(ValueError, match="contact_sensors must be True or False"):
        gym.make(ENV_ID, contact_sensors=value)


def test_passes_the_gymnasium_checker_with_contacts():
    from gymnasium.utils.env_checker import check_env

    env = gym.make(ENV_ID, contact_sensors=True)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()
