"""The PyBullet env's own test suite, run on the MuJoCo twin (engine="mujoco"): the same test
functions of test_env.py and test_env_conventions.py, with every env they make or are given
made on MuJoCo. Left out, and why: the tests that reach into PyBullet itself (a NaN written
through pybullet, the centre of mass from pybullet's link states, the GUI and its display
checks; test_mujoco_parity checks MuJoCo's centre of mass), the ones about how the module imports,
and those measured by another test here (the friction keyword: test_mujoco_env)."""

from __future__ import annotations

import functools

import gymnasium as gym
import pytest

pytest.importorskip("mujoco", reason="mujoco is not installed (it is in the test install: pip install '.[test]')")

import test_env  # noqa: E402
import test_env_conventions  # noqa: E402

from humanoid_crawl_env.mujoco_env import HumanoidCrawlMujocoEnv  # noqa: E402

PLAIN = [
    (test_env, "test_spaces"), (test_env, "test_starts_standing_and_falling_does_not_end_the_episode"),
    (test_env, "test_envs_in_one_process_are_independent"), (test_env, "test_async_vector_env_matches_serial"),
    (test_env, "test_control_and_physics_rates_are_keywords"), (test_env, "test_rgb_array_render_without_display"),
    (test_env, "test_close_twice_and_pickle"), (test_env, "test_passes_gymnasium_env_checker"),
    (test_env, "test_passes_stable_baselines3_env_checker"),
    (test_env_conventions, "test_seeded_resets_and_steps_are_data_equivalent_and_seeds_differ"),
    (test_env_conventions, "test_reset_after_close_reconnects_and_step_after_close_says_reset"),
    (test_env_conventions, "test_pickled_env_continues_identically"),
]
WITH_ENV = ["test_zero_action_spends_no_energy", "test_constant_action_spends_known_energy",
            "test_out_of_range_actions_are_clipped", "test_info_measures_and_reward_terms",
            "test_same_seed_same_actions_bit_identical_across_resets_and_envs",
            "test_play_gives_the_measures_of_stepping_bit_for_bit"]


@pytest.fixture
def on_mujoco(monkeypatch):
    """gym.make and HumanoidCrawlEnv(...) in the borrowed tests make the MuJoCo twin."""
    real, real_vec = gym.make, gym.make_vec

    def make(env_id, *args, **kwargs):
        kwargs.setdefault("engine", "mujoco")
        return real(env_id, *args, **kwargs)

    def make_vec(env_id, *args, **kwargs):
        kwargs.setdefault("engine", "mujoco")
        return real_vec(env_id, *args, **kwargs)

    monkeypatch.setattr(gym, "make", make)
    monkeypatch.setattr(gym, "make_vec", make_vec)
    monkeypatch.setattr(test_env, "HumanoidCrawlEnv", HumanoidCrawlMujocoEnv)
    monkeypatch.setattr(test_env_conventions, "ENV_ID", "humanoid_crawl_env:HumanoidCrawl-v0")


def _params(fn):
    """A parametrized test's cases, as (id, kwargs)."""
    marks = [m for m in getattr(fn, "pytestmark", []) if m.name == "parametrize"]
    if not marks:
        return [("", {})]
    names, values = marks[0].args
    names = [n.strip() for n in names.split(",")] if isinstance(names, str) else list(names)
    return [(str(i), dict(zip(names, v if len(names) > 1 else (v,)))) for i, v in enumerate(values)]


CASES = [pytest.param(functools.partial(getattr(module, name), **kwargs), id=f"{name}[{case}]" if case else name)
         for module, name in PLAIN for case, kwargs in _params(getattr(module, name))]
ENV_CASES = [pytest.param(name, kwargs, id=f"{name}[{case}]" if case else name)
             for name in WITH_ENV + ["test_bad_actions_raise_value_error_naming_the_problem"]
             for case, kwargs in _params(getattr(test_env, name))]
KEYWORD_CASES = [pytest.param(kwargs, id=f"bad_keywords[{case}]")
                 for case, kwargs in _params(test_env.test_bad_keywords_raise_value_error)]


@pytest.mark.parametrize("test", CASES)
def test_the_pybullet_envs_test_holds_on_mujoco(test, on_mujoco):
    test()


@pytest.mark.parametrize("name, kwargs", ENV_CASES)
def test_the_pybullet_envs_test_holds_on_mujoco_given_an_env(name, kwargs, on_mujoco):
    env = HumanoidCrawlMujocoEnv()
    try:
        getattr(test_env, name)(env, **kwargs)
    finally:
        env.close()


@pytest.mark.parametrize("kwargs", KEYWORD_CASES)
def test_bad_keywords_are_refused_on_mujoco_too(kwargs, on_mujoco):
    test_env.test_bad_keywords_raise_value_error(**kwargs)


def test_the_borrowed_tests_really_make_mujoco_envs(on_mujoco):
    assert isinstance(gym.make(test_env.ENV_ID).unwrapped, HumanoidCrawlMujocoEnv)
    assert isinstance(test_env.HumanoidCrawlEnv(), HumanoidCrawlMujocoEnv)
    vec = gym.make_vec(test_env.ENV_ID, num_envs=1, vectorization_mode="sync")
    assert isinstance(vec.envs[0].unwrapped, HumanoidCrawlMujocoEnv)
    vec.close()
