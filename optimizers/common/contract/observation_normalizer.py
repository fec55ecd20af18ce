"""A trained policy's observation normalisation, from its statistics alone: what an RL plugin
evaluates and replays its policy with (PPO's and SAC's, both trained under SB3's ``VecNormalize``).

NumPy only: a replay needs no environment wrapper, and ``import optimizers.common`` no torch."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from stable_baselines3.common.vec_env import VecNormalize


class ObservationNormalizer:
    """``VecNormalize.normalize_obs`` from its statistics alone, operation for operation (so a
    replayed policy sees the very inputs it was evaluated on): clip((obs - mean) /
    sqrt(var + epsilon), -clip_obs, clip_obs), as float32.

    ``mean``, ``var``: the running mean and variance of each observation (float64, as
    ``VecNormalize``'s ``RunningMeanStd`` keeps them); ``epsilon``: added to the variance
    (SB3's default 1e-8); ``clip_obs``: the bound of a normalised observation (SB3's default 10)."""

    def __init__(self, mean: np.ndarray, var: np.ndarray, epsilon: float, clip_obs: float) -> None:
        self.mean, self.var = np.asarray(mean, dtype=np.float64), np.asarray(var, dtype=np.float64)
        self.epsilon, self.clip_obs = float(epsilon), float(clip_obs)

    @classmethod
    def of(cls, vec_normalize: VecNormalize) -> ObservationNormalizer:
        """The statistics of ``vec_normalize`` as they are now (copied: training goes on updating
        its own)."""
        rms = vec_normalize.obs_rms
        return cls(rms.mean.copy(), rms.var.copy(), vec_normalize.epsilon, vec_normalize.clip_obs)

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        """``obs`` normalised: the same float32 numbers ``VecNormalize.normalize_obs`` returns."""
        return np.clip((obs - self.mean) / np.sqrt(self.var + self.epsilon), -self.clip_obs,
                       self.clip_obs).astype(np.float32)
