"""A trained SB3 policy as a controller: what an RL plugin evaluates during training and its
controller kind's loader replays (PPO's ``SB3PolicyController``, SAC's ``SACActorController``).

NumPy at import; torch only when the controller arrives in a pool worker."""

from __future__ import annotations

from typing import Any

import numpy as np

from .controllers import Controller
from .observation_normalizer import ObservationNormalizer


class PolicyController(Controller):
    """A trained policy as a controller: normalise the observation with the saved statistics
    (``normalization``, None for raw observations), return the policy's deterministic action
    (``policy.predict(obs, deterministic=True)``: any SB3 policy or actor, whose action is in
    the action space's [-1, 1]). Closed-loop: the time argument is not used (the observation
    carries the env's phase clock)."""

    def __init__(self, policy: Any, normalization: ObservationNormalizer | None) -> None:
        self.policy = policy
        self.normalization = normalization

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Arriving in a pool worker (sent in memory by the evaluator, never read from a file):
        run on one torch thread there, as training does, so that two workers on two cores do
        not each start a thread per core beside their physics."""
        import torch

        self.__dict__.update(state)
        torch.set_num_threads(1)

    def act(self, observation: np.ndarray, time: float) -> np.ndarray:
        obs = np.asarray(observation, dtype=np.float32)
        if self.normalization is not None:
            obs = self.normalization.normalize_obs(obs)
        action, _ = self.policy.predict(obs, deterministic=True)
        return action
