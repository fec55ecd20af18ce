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


# -- harness fixtures ------------------------------------------------------------------------------
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
if str(EXAMPLES) not in sys.path:
    sys.path.insert(0, str(EXAMPLES))


@pytest.fixture
def tiny_problem():
    """A 2 s trial whose start point is taken at 0.5 s: small enough for many trials in a test."""
    from optimizers import Problem

    return Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5})
