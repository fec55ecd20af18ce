"""A diverged state ends the episode, flagged and explained, in both engines, and is never
tallied as a result: ``info["diverged"]`` in every info, ``divergence_reason`` and
``termination_reason`` on the step that diverged, and the same in ``play`` and ``play_policy``'s
measures, bit for bit."""

from __future__ import annotations

import importlib.util
import math
import re

import gymnasium as gym
import numpy as np
import pybullet as p
import pytest

from humanoid_crawl_env.divergence import MAX_PELVIS_SPEED, divergence_reason

ENV_ID = "humanoid_crawl_env:HumanoidCrawl-v0"
HAS_MUJOCO = importlib.util.find_spec("mujoco") is not None
NEEDS_MUJOCO = pytest.mark.skipif(not HAS_MUJOCO, reason="mujoco is not installed (it is in the test install: "
                                                         "pip install '.[test]')")
ENGINES = ["pybullet", pytest.param("mujoco", marks=NEEDS_MUJOCO)]
GAIT = 0.6 * np.sin(2 * np.pi * np.arange(1200)[:, None] / 60 + np.arange(20))
"""20 s of a 1 Hz torque pattern, a different phase per motor."""
SANE_STEPS = 150
"""Control steps (2.5 s, past the start point at 2 s) played before the divergence is made."""
COMPARED = ("time", "distance", "energy", "efficiency", "diverged", "divergence_reason")


def kick(env, speed: float) -> None:
    """Set the pelvis moving at ``speed`` m/s along +x, in the env's own engine."""
    if hasattr(env, "_data"):
        env._data.qvel[0] = speed
    else:
        p.resetBaseVelocity(env.humanoid.body, [speed, 0.0, 0.0], physicsClientId=env._client)


def sane_start(engine: str, **kwargs):
    env = gym.make(ENV_ID, engine=engine, **kwargs).unwrapped
    obs, info = env.reset(seed=0)
    assert info["diverged"] is False and "divergence_reason" not in info
    env.play(GAIT[:SANE_STEPS])
    return env


def test_the_reason_names_what_was_exceeded_and_when():
    start = (0.0, 0.0, 1.0)
    assert divergence_reason((1.0, 0.0, 1.0), (2.0, 0.0, 0.0), start, 1.0) is None
    assert divergence_reason((1.0, 0.0, 1.0), (1.2e5, 0.0, 0.0), start, 7.1) == \
        "pelvis speed 1.2e+05 m/s above 50 m/s at t = 7.10 s"
    assert divergence_reason((300.0, 0.0, 1.0), (1.0, 0.0, 0.0), start, 2.0) == \
        "pelvis 300 m from its start, beyond 50 m/s x 2.00 s, at t = 2.00 s"
    assert divergence_reason((math.nan, 0.0, 1.0), (0.0, 0.0, 0.0), start, 0.5) == \
        "non-finite pelvis state at t = 0.50 s"
    assert divergence_reason((1.0, 0.0, 1.0), (0.0, 0.0, 0.0), start, 7.1, "QACC unstable (mjWARN_BADQACC)") == \
        "QACC unstable (mjWARN_BADQACC) at t = 7.10 s"


@pytest.mark.parametrize("engine", ENGINES)
def test_every_info_and_measures_say_diverged_false_on_a_sane_episode(engine):
    env = gym.make(ENV_ID, engine=engine, pushes=200.0, push_interval=0.5)
    _, info = env.reset(seed=0)
    assert info["diverged"] is False
    for action in GAIT[:300]:
        _, _, terminated, _, info = env.step(action)
        assert info["diverged"] is False and not terminated and "divergence_reason" not in info
    base = env.unwrapped
    base.reset(seed=0)
    terminated, measures = base.play(GAIT)
    assert measures["diverged"] is False and not terminated and "divergence_reason" not in measures
    obs, _ = base.reset(seed=0)
    terminated, measures = base.play_policy(lambda o, t: np.zeros(20), 120, obs)
    assert measures["diverged"] is False and not terminated
    env.close()


@pytest.mark.parametrize("engine", ENGINES)
def test_an_absurd_pelvis_speed_ends_the_episode_flagged_and_pays_no_progress(engine):
    env = sane_start(engine)
    _, _, _, _, before = env.step(GAIT[SANE_STEPS])
    assert before["distance"] > 0 and before["diverged"] is False
    kick(env, 1e2)  # 100 m/s: past the bound, within what either integrator takes (1,000 m/s sets off
    _, reward, terminated, truncated, info = env.step(GAIT[SANE_STEPS + 1])  # MuJoCo's own warning first)
    assert terminated and not truncated and info["diverged"] is True
    assert re.fullmatch(r"pelvis speed \S+ m/s above 50 m/s at t = 2\.53 s", info["divergence_reason"])
    assert info["termination_reason"] == info["divergence_reason"]
    assert info["reward_progress"] == 0.0 and reward == info["reward_energy"] < 0
    assert info["distance"] == before["distance"] and np.array_equal(info["start_point"], before["start_point"])
    assert info["energy"] > before["energy"]  # the step's energy is spent all the same
    # a step after it (undefined in Gymnasium) says the same and tallies no distance
    _, _, terminated, _, again = env.step(GAIT[0])
    assert terminated and again["divergence_reason"] == info["divergence_reason"]
    assert again["distance"] == before["distance"]
    env.close()


@pytest.mark.parametrize("engine", ENGINES)
def test_play_and_play_policy_say_bit_for_bit_what_step_says(engine):
    stepped = sane_start(engine)
    kick(stepped, 1e5)
    infos = [stepped.step(a)[4] for a in GAIT[SANE_STEPS:SANE_STEPS + 1]]
    played = sane_start(engine)
    kick(played, 1e5)
    terminated, measures = played.play(GAIT[SANE_STEPS:SANE_STEPS + 40])
    assert terminated and measures["diverged"] is True
    assert measures["divergence_reason"] == infos[-1]["divergence_reason"]
    assert measures["time"] == infos[-1]["time"] and measures["energy"] == infos[-1]["energy"]
    assert math.isfinite(measures["distance"]) and measures["distance"] <= MAX_PELVIS_SPEED * measures["time"]
    # play_policy records every step, as step does: its measures are step's info, key for key
    obs_env = gym.make(ENV_ID, engine=engine).unwrapped
    obs, _ = obs_env.reset(seed=0)
    policy_actions = iter(GAIT)
    terminated, _ = obs_env.play_policy(lambda o, t: next(policy_actions), SANE_STEPS, obs)
    assert not terminated
    kick(obs_env, 1e5)
    terminated, measures = obs_env.play_policy(lambda o, t: next(policy_actions), 40, obs)
    assert terminated
    assert {k: measures[k] for k in COMPARED} == {k: infos[-1][k] for k in COMPARED}
    for env in (stepped, played, obs_env):
        env.close()


def test_a_pelvis_that_jumps_away_with_no_speed_is_flagged():
    env = sane_start("pybullet")
    p.resetBasePositionAndOrientation(env.humanoid.body, [1000.0, 0.0, 1.0], [0, 0, 0, 1],
                                      physicsClientId=env._client)
    _, _, terminated, _, info = env.step(np.zeros(20))
    assert terminated and info["diverged"] is True
    assert re.fullmatch(r"pelvis \S+ m from its start, beyond 50 m/s x 2\.52 s, at t = 2\.52 s",
                        info["divergence_reason"])
    env.close()


@NEEDS_MUJOCO
def test_mujocos_own_instability_warnings_end_the_episode_by_name():
    env = sane_start("mujoco")
    env._data.qvel[6:] = 1e9  # the joints: finite, but the accelerations go beyond MuJoCo's 1e10 at once
    terminated, measures = env.play(GAIT[SANE_STEPS:SANE_STEPS + 10])
    assert terminated and measures["diverged"] is True
    assert re.search(r"QACC(, QVEL)?(, QPOS)? unstable \(mjWARN_BADQACC(, mjWARN_BADQVEL)?(, mjWARN_BADQPOS)?\) "
                     r"at t = 2\.52 s$", measures["divergence_reason"])
    _, info = env.reset(seed=0)  # reset clears the warnings: a new episode is sane again
    assert info["diverged"] is False
    _, _, terminated, _, info = env.step(GAIT[0])
    assert not terminated and info["diverged"] is False
    env.close()


@pytest.mark.parametrize("engine", ENGINES)
def test_a_diverged_step_from_a_non_finite_state_keeps_the_non_finite_reason(engine):
    env = sane_start(engine)
    kick(env, math.nan)
    _, reward, terminated, _, info = env.step(np.zeros(20))
    assert terminated and info["diverged"] is True and np.isfinite(reward)
    assert info["divergence_reason"].startswith("non-finite pelvis state")
    assert info["divergence_reason"].endswith(" at t = 2.52 s")
    env.close()
