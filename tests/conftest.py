import numpy as np
import pytest

from humanoid_crawl_env import HumanoidCrawlEnv


@pytest.fixture
def env():
    e = HumanoidCrawlEnv()
    yield e
    e.close()


def periodic_action(t: int, control_hz: int = 60) -> np.ndarray:
    """A fixed 1 Hz torque pattern, different phase per motor."""
    return (0.6 * np.sin(2 * np.pi * t / control_hz + np.arange(20))).astype(np.float32)


def rollout(env, steps: int, seed: int = 0):
    """Run ``periodic_action`` for ``steps``; return stacked observations, rewards and infos."""
    obs, info = env.reset(seed=seed)
    observations, rewards, infos = [obs], [], [info]
    for t in range(steps):
        obs, reward, terminated, truncated, info = env.step(periodic_action(t))
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
    return np.array(observations), np.array(rewards), infos
