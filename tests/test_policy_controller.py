"""A trained SB3 policy as a controller (:class:`optimizers.common.PolicyController`), which PPO's and
SAC's controllers are: the policy's deterministic action on the normalised observation, the same
after it is sent to a pool worker, where it runs on one torch thread."""

from __future__ import annotations

import pickle

import numpy as np
import torch
from stable_baselines3.common.policies import ActorCriticPolicy

from optimizers.common import ObservationNormalizer, PolicyController, Problem


def test_it_acts_as_the_policy_does_on_normalised_observations_also_after_pickling():
    env = Problem().make_env()
    observation, _ = env.reset(seed=0)
    torch.manual_seed(0)
    policy = ActorCriticPolicy(env.observation_space, env.action_space, lr_schedule=lambda _: 0.0, net_arch=[16])
    env.close()
    shape = observation.shape
    normalization = ObservationNormalizer(np.full(shape, 0.1), np.full(shape, 4.0), 1e-8, 10.0)
    controller = PolicyController(policy, normalization)
    expected, _ = policy.predict(normalization.normalize_obs(observation.astype(np.float32)), deterministic=True)
    action = controller.act(observation, 0.0)
    assert action.shape == env.action_space.shape and np.array_equal(action, expected)
    assert not np.array_equal(action, PolicyController(policy, None).act(observation, 0.0))  # the statistics count
    threads = torch.get_num_threads()
    try:
        sent = pickle.loads(pickle.dumps(controller))  # as the process pool sends it, in memory
        assert np.array_equal(sent.act(observation, 0.0), action) and torch.get_num_threads() == 1
    finally:
        torch.set_num_threads(threads)
