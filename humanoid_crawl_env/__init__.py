"""HumanoidCrawl-v0: the articulated humanoid of Rosen (2008) as a Gymnasium environment.

``import humanoid_crawl_env`` registers ``HumanoidCrawl-v0``; so does
``gymnasium.make("humanoid_crawl_env:HumanoidCrawl-v0")`` with no prior import.
"""

from gymnasium.envs.registration import register, registry

from .body import MIRROR_INDEX, MIRROR_SIGN, MOTOR_NAMES, MOTORS, NUM_MOTORS, Motor, mirror_action
from .env import HumanoidCrawlEnv
from .tally import EpisodeTally, efficiency

ENV_ID = "HumanoidCrawl-v0"
EPISODE_SECONDS = 20.0
"""s, one trial of the paper (§2.3)."""

if ENV_ID not in registry:
    register(
        id=ENV_ID,
        entry_point="humanoid_crawl_env.env:HumanoidCrawlEnv",
        max_episode_steps=int(EPISODE_SECONDS * 60),  # 20 s at the default 60 Hz control
    )

__all__ = [
    "ENV_ID", "EPISODE_SECONDS", "HumanoidCrawlEnv", "EpisodeTally", "efficiency", "Motor",
    "MOTORS", "MOTOR_NAMES", "NUM_MOTORS", "MIRROR_INDEX", "MIRROR_SIGN", "mirror_action",
]
