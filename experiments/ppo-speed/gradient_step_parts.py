"""Where a PPO gradient step's time goes, and what SB3's logging-only operations cost.

One rollout buffer of rl-zoo3's size (2,048 steps x 8 environments, synthetic data of the
humanoid's 53 observations and 20 actions), the 64 x 64 policy and value nets with fused Adam,
one torch thread. Prints (1) SB3's own ``PPO.train`` against the very same loop without the
operations that only feed its logger (the losses' ``.item()``, the clip fraction, the
approximate KL, the explained variance), with a check that both end at bit-identical weights,
and (2) the time of each part of a gradient step.

    .venv/bin/python experiments/ppo-speed/gradient_step_parts.py
"""
import time

import gymnasium as gym
import numpy as np
import torch as th
from stable_baselines3 import PPO
from stable_baselines3.common.logger import Logger
from stable_baselines3.common.vec_env import DummyVecEnv
from torch.nn import functional as F

N_ENVS, N_STEPS, BATCH, OBS, ACT = 8, 2048, 64, 53, 20


class Shapes(gym.Env):
    """Only the spaces: the rollout buffer is filled with synthetic data."""
    observation_space = gym.spaces.Box(-np.inf, np.inf, (OBS,), np.float32)
    action_space = gym.spaces.Box(-1, 1, (ACT,), np.float32)

    def reset(self, seed=None, options=None):
        return np.zeros(OBS, np.float32), {}

    def step(self, action):
        return np.zeros(OBS, np.float32), 0.0, False, False, {}


def model(n_epochs: int) -> PPO:
    m = PPO("MlpPolicy", DummyVecEnv([Shapes] * N_ENVS), n_steps=N_STEPS, batch_size=BATCH, n_epochs=n_epochs,
            seed=0, device="cpu", policy_kwargs={"net_arch": {"pi": [64, 64], "vf": [64, 64]},
                                                 "optimizer_kwargs": {"eps": 1e-5, "fused": True}})
    m.set_logger(Logger(None, []))
    g = np.random.default_rng(1)
    b = m.rollout_buffer
    b.observations[:] = g.normal(size=b.observations.shape)
    b.actions[:] = g.uniform(-1, 1, size=b.actions.shape)
    b.rewards[:] = g.normal(size=b.rewards.shape)
    b.episode_starts[:] = 0
    with th.no_grad():
        values, log_prob, _ = m.policy.evaluate_actions(th.as_tensor(b.observations.reshape(-1, OBS)),
                                                        th.as_tensor(b.actions.reshape(-1, ACT)))
    b.values[:] = values.numpy().reshape(N_STEPS, N_ENVS)
    b.log_probs[:] = log_prob.numpy().reshape(N_STEPS, N_ENVS)
    b.compute_returns_and_advantage(th.zeros(N_ENVS), np.zeros(N_ENVS))
    b.full = True
    m._current_progress_remaining = 1.0
    return m


def train_without_logging(m: PPO) -> None:
    """SB3 2.9's ``PPO.train`` for this configuration (no value clipping, no target KL), less
    the operations whose results only reach the logger."""
    m.policy.set_training_mode(True)
    m._update_learning_rate(m.policy.optimizer)
    clip_range = m.clip_range(m._current_progress_remaining)
    for _ in range(m.n_epochs):
        for data in m.rollout_buffer.get(m.batch_size):
            values, log_prob, entropy = m.policy.evaluate_actions(data.observations, data.actions)
            values = values.flatten()
            advantages = (data.advantages - data.advantages.mean()) / (data.advantages.std() + 1e-8)
            ratio = th.exp(log_prob - data.old_log_prob)
            policy_loss = -th.min(advantages * ratio, advantages * th.clamp(ratio, 1 - clip_range, 1 + clip_range)).mean()
            value_loss = F.mse_loss(data.returns, values)
            loss = policy_loss + m.ent_coef * -th.mean(entropy) + m.vf_coef * value_loss
            m.policy.optimizer.zero_grad()
            loss.backward()
            th.nn.utils.clip_grad_norm_(m.policy.parameters(), m.max_grad_norm)
            m.policy.optimizer.step()
        m._n_updates += 1


def parts(m: PPO) -> dict[str, float]:
    """Milliseconds per gradient step of each part of one epoch."""
    spent: dict[str, float] = {}
    params = list(m.policy.parameters())
    n = 0
    t = time.perf_counter()

    def tick(name: str) -> None:
        nonlocal t
        now = time.perf_counter()
        spent[name] = spent.get(name, 0.0) + now - t
        t = now

    for data in m.rollout_buffer.get(m.batch_size):
        n += 1
        tick("minibatch from the buffer")
        latent_pi, latent_vf = m.policy.mlp_extractor(m.policy.extract_features(data.observations))
        tick("MLP forward (policy and value)")
        distribution = m.policy._get_action_dist_from_latent(latent_pi)
        log_prob = distribution.log_prob(data.actions)
        values = m.policy.value_net(latent_vf).flatten()
        entropy = distribution.entropy()
        tick("distribution, log-prob, value, entropy")
        advantages = (data.advantages - data.advantages.mean()) / (data.advantages.std() + 1e-8)
        ratio = th.exp(log_prob - data.old_log_prob)
        policy_loss = -th.min(advantages * ratio, advantages * th.clamp(ratio, 0.8, 1.2)).mean()
        loss = policy_loss + 0.0 * -th.mean(entropy) + 0.5 * F.mse_loss(data.returns, values)
        tick("loss")
        m.policy.optimizer.zero_grad()
        tick("zero_grad")
        loss.backward()
        tick("backward")
        th.nn.utils.clip_grad_norm_(params, 0.5)
        tick("clip_grad_norm_")
        m.policy.optimizer.step()
        tick("Adam step (fused)")
    return {name: 1e3 * s / n for name, s in spent.items()}


def main() -> None:
    th.set_num_threads(1)
    times: dict[str, list[float]] = {"SB3 PPO.train": [], "without logging": []}
    for _ in range(3):
        weights = []
        for name, train in (("SB3 PPO.train", PPO.train), ("without logging", train_without_logging)):
            m = model(n_epochs=2)
            t = time.perf_counter()
            train(m)
            times[name].append(time.perf_counter() - t)
            weights.append([p.detach().clone() for p in m.policy.parameters()])
        assert all(th.equal(a, b) for a, b in zip(*weights)), "the two loops ended at different weights"
    steps = 2 * N_ENVS * N_STEPS // BATCH
    print(f"two epochs ({steps} gradient steps of {BATCH}), ms a gradient step, median of 3 interleaved runs;"
          " the same weights at the end: True")
    for name, ts in times.items():
        print(f"  {name:<20} {1e3 * float(np.median(ts)) / steps:6.3f}")
    print(f"  ratio SB3 / without logging: {np.median(times['SB3 PPO.train']) / np.median(times['without logging']):.3f}")
    rows = [parts(model(n_epochs=1)) for _ in range(3)]
    print("parts of a gradient step, ms (median of 3 epochs)")
    for name in rows[0]:
        print(f"  {name:<42} {float(np.median([r[name] for r in rows])):6.3f}")
    print(f"  {'total':<42} {float(np.median([sum(r.values()) for r in rows])):6.3f}")


if __name__ == "__main__":
    main()
