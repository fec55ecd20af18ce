"""The observation statistics a trained policy is evaluated and replayed with
(:class:`optimizers.common.ObservationNormalizer`): SB3's ``VecNormalize`` to the bit, and a copy
that training goes on without."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from humanoid_crawl_env import ENV_ID
from optimizers.common import ObservationNormalizer


def test_it_normalises_as_vecnormalize_does_and_keeps_the_statistics_it_was_made_with():
    vec = VecNormalize(DummyVecEnv([lambda: gym.make(ENV_ID)]), norm_obs=True, norm_reward=False, clip_obs=5.0)
    vec.seed(0)
    vec.reset()
    rng = np.random.default_rng(0)
    for _ in range(30):  # statistics of a few real, varied observations
        vec.step(rng.uniform(-1, 1, size=(1, *vec.action_space.shape)).astype(np.float32))
    normalizer = ObservationNormalizer.of(vec)
    raw = vec.get_original_obs()
    extreme = raw * 1e6  # far outside: clipped at clip_obs
    for obs in (raw, extreme):
        expected = vec.normalize_obs(obs)
        got = normalizer.normalize_obs(obs)
        assert got.dtype == np.float32 and np.array_equal(got, expected.astype(np.float32))
    assert np.abs(normalizer.normalize_obs(extreme)).max() == 5.0
    before = normalizer.mean.copy()
    vec.step(np.zeros((1, *vec.action_space.shape), dtype=np.float32))
    assert np.array_equal(normalizer.mean, before) and not np.array_equal(vec.obs_rms.mean, before)
    vec.close()
