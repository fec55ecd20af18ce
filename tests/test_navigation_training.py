"""Training on HumanoidCrawlNavigate-v0 through the harness: ``--env`` and the fitness ``course_progress``."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

from humanoid_crawl_env import NAVIGATE_ENV_ID
from optimizers.common import Problem
from optimizers.common.cli import main


def test_course_progress_is_the_course_closed_and_only_on_the_navigation_env():
    """The limp body falls on its back, its centre of mass landing about 0.55 m behind where it
    stood: of a course [-0.5, 0] -> [-0.5, 2], the first leg (0.5 m) is closed."""
    env = gym.make(NAVIGATE_ENV_ID, waypoints=[[-0.5, 0.0], [-0.5, 2.0]], reach_radius=0.3, start_time=0.1)
    env.reset(seed=0)
    assert env.step(np.zeros(20, dtype=np.float32))[4]["course_progress"] == 0.0  # before start_time
    for _ in range(90):
        info = env.step(np.zeros(20, dtype=np.float32))[4]
    env.close()
    assert info["waypoints_reached"] == 1
    left = info["target_distance"]
    assert info["course_progress"] == pytest.approx(0.5 + max(0.0, 2.0 - left), abs=1e-12)
    with pytest.raises(ValueError, match="course_progress .* needs the navigation env"):
        Problem(fitness="course_progress")


def test_ppo_trains_on_the_navigation_env_from_the_command_line(tmp_path, capsys):
    out = tmp_path / "ppo-nav"
    code = main(["run", "ppo", "--env", NAVIGATE_ENV_ID, "--fitness", "course_progress", "--episode-seconds", "3",
                 "--env-kw", "start_time=0.5", "--budget", "8", "--evaluator", "serial", "--no-progress",
                 "--option", "n_envs=1", "--option", "n_steps=16", "--option", "batch_size=16",
                 "--option", "n_epochs=1", "--option", "n_evaluations=1", "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    best = json.loads((out / "best.json").read_text())
    assert best["kind"] == "sb3_ppo" and best["problem"]["env_id"] == NAVIGATE_ENV_ID
    assert best["problem"]["fitness"] == "course_progress"
    run = json.loads((out / "run.json").read_text())
    assert run["problem"]["env_id"] == NAVIGATE_ENV_ID
