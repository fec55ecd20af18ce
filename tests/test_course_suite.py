"""The held-out course suite (issue 48, item 5): 20 drawn courses from seeds no training reaches."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from humanoid_crawl_env import NAVIGATE_ENV_ID
from humanoid_crawl_env.course_suite import (COURSE_SUITE_SEED_BASE, COURSE_SUITE_SIZE, course_suite, suite_course,
                                             suite_record, suite_seeds)
from optimizers.common import Problem
from optimizers.common.running.comparison import MAX_FINAL_EPISODES
from optimizers.common.trials import robustness
from optimizers.common.trials.scenarios import MAX_RUN_SEED, TRAINING_SEED_LIMIT, scenario_seeds


def test_the_suite_is_twenty_courses_of_the_drawn_kind_and_the_env_draws_each_for_its_seed():
    suite = course_suite()
    assert len(suite) == COURSE_SUITE_SIZE == 20
    for seed, course in suite:
        assert course.shape == (3, 2)
        points = np.vstack((np.zeros(2), course))
        legs = np.diff(points, axis=0)
        assert ((np.hypot(*legs.T) >= 1.5) & (np.hypot(*legs.T) <= 3.0)).all()  # draw_course's defaults
        headings = np.concatenate(([0.0], np.arctan2(legs[:, 1], legs[:, 0])))
        turns = (np.diff(headings) + math.pi) % (2 * math.pi) - math.pi
        assert (np.abs(turns) <= math.radians(90) + 1e-9).all()
    env = gym.make(NAVIGATE_ENV_ID)
    for i in (0, COURSE_SUITE_SIZE - 1):  # the course HumanoidCrawlNavigate-v0 itself draws for the seed
        _, info = env.reset(seed=COURSE_SUITE_SEED_BASE + i)
        np.testing.assert_array_equal(info["waypoints"], suite_course(i))
    env.close()
    record = suite_record()
    assert record["name"] == "held-out-courses-v1" and record["seed_base"] == COURSE_SUITE_SEED_BASE
    assert record == suite_record() and len(record["courses"]) == 20  # the same suite on every call
    assert suite_record(2)["courses"] == record["courses"][:2]


def test_no_seed_the_harness_trains_or_evaluates_on_reaches_the_suite():
    lowest = COURSE_SUITE_SEED_BASE
    # training: a run's seed and its environments' seed + i (SB3's rule), the K scenario seeds
    assert MAX_RUN_SEED + 1_000_000 < TRAINING_SEED_LIMIT < lowest
    rng = np.random.default_rng(0)
    for run_seed in [0, MAX_RUN_SEED, *rng.integers(0, MAX_RUN_SEED, 20).tolist()]:
        for generation in (0, 1, 10_000):
            assert max(scenario_seeds(run_seed, generation, 100)) < TRAINING_SEED_LIMIT
    # held-out evaluations: the final one, a sweep's validation, the robustness suite
    assert robustness.FINAL_SEED_BASE + MAX_FINAL_EPISODES < lowest
    assert robustness.VALIDATION_SEED_BASE + MAX_FINAL_EPISODES < lowest
    assert robustness.SUITE_SEED_BASE + 1000 * len(robustness.SUITE) + 1000 < lowest
    assert max(suite_seeds()) < 2**31  # a seed every engine and generator takes
    with pytest.raises(ValueError, match="1 to 20 courses"):
        suite_seeds(21)


def test_a_navigation_trainers_environments_never_draw_a_suite_course():
    """A trainer's environment i resets first with the run's seed + i, then draws every later
    course from its own generator (SB3's VecEnv rule): none of them is a suite course."""
    suite = {tuple(course.round(9).ravel()) for _, course in course_suite()}
    env = Problem(env_id=NAVIGATE_ENV_ID, episode_seconds=3.0).make_env()
    drawn = []
    for run_seed in (0, MAX_RUN_SEED):
        for i in range(2):
            drawn.append(env.reset(seed=run_seed + i)[1]["waypoints"])
            drawn += [env.reset()[1]["waypoints"] for _ in range(15)]
    env.close()
    assert len({tuple(c.round(9).ravel()) for c in drawn}) == len(drawn)  # every course a new one
    assert not suite & {tuple(c.round(9).ravel()) for c in drawn}
