"""Directed objectives: a commanded motion scored in the body's frame at the start time (§1)."""

import json
import math
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import humanoid_crawl_env  # noqa: F401  (registers the env)
from humanoid_crawl_env import MOTOR_NAMES, mirror_action
from humanoid_crawl_env.directed import (DIRECTED_FITNESSES, HeadingTally, directed_fitnesses, pelvis_heading,
                                         wrap_angle)
from humanoid_crawl_env.muscles import NUM_MUSCLES
from optimizers import FITNESSES, Problem, rollout
from optimizers.common import OpenLoopController


def _quaternion(axis, angle):
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return (*(math.sin(angle / 2) * axis), math.cos(angle / 2))


def _compose(q1, q2):
    """The rotation q1 * q2 (q2 first, then q1), quaternions (x, y, z, w)."""
    x1, y1, z1, w1 = q1
    x2, y2, z2, w2 = q2
    return (w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2, w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2, w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2)


@pytest.mark.parametrize("posture, pitch_roll", [
    ("standing", None), ("prone", ((0, 1, 0), math.pi / 2)), ("supine", ((0, 1, 0), -math.pi / 2)),
    ("on its right side", ((1, 0, 0), math.pi / 2)), ("on its left side", ((1, 0, 0), -math.pi / 2)),
])
@pytest.mark.parametrize("yaw", [0.0, 1.0, -2.5, 3.0])
def test_the_heading_is_where_the_body_faces_or_its_head_points_in_every_lying_posture(posture, pitch_roll, yaw):
    posture_q = (0.0, 0.0, 0.0, 1.0) if pitch_roll is None else _quaternion(*pitch_roll)
    q = _compose(_quaternion((0, 0, 1), yaw), posture_q)  # lie down, then turn about the vertical
    assert math.isclose(pelvis_heading(q), yaw, abs_tol=1e-9)


def test_the_yaw_change_is_unwrapped_so_two_turns_are_four_pi():
    tally = HeadingTally(start_time=1.0, window=0.0)  # the instant's heading
    tally.record(0.5, 2.0)  # before the start: not counted
    for i in range(101):
        tally.record(1.0 + i / 60, math.remainder(0.3 + i * 4 * math.pi / 100, 2 * math.pi))
    assert tally.start_heading == pytest.approx(0.3)
    assert tally.yaw_change == pytest.approx(4 * math.pi)


def test_the_heading_is_averaged_over_a_cycle_so_a_gaits_swing_sets_neither_frame_nor_turn():
    """A pelvis swinging +-0.7 rad once a second about a heading of 3.0 rad (across +-pi), then
    turning steadily at 0.5 rad/s: the frame is 3.0 whatever the phase, the turn 0.5 rad a second."""
    def heading(t):
        return math.remainder(3.0 + 0.7 * math.sin(2 * math.pi * t) + 0.5 * max(0.0, t - 3.0), 2 * math.pi)

    for start in (2.0, 2.25, 2.75):
        averaged, instant = HeadingTally(start, window=1.0), HeadingTally(start, window=0.0)
        for i in range(1, 6 * 60 + 1):
            for tally in (averaged, instant):
                tally.record(i / 60, heading(i / 60))
        assert averaged.start_heading == pytest.approx(3.0, abs=1e-9)
        last_cycle = np.arange(301, 361) / 60  # the window's steps: its mean time is 5.5 s and half a step
        assert averaged.yaw_change == pytest.approx(0.5 * (last_cycle.mean() - 3.0), abs=1e-9)
        if start in (2.25, 2.75):  # the swing at its extremes
            assert abs(wrap_angle(instant.start_heading - 3.0)) > 0.5  # the instant's is the swing's phase


def test_directed_fitnesses_are_never_negative_and_a_turn_pays_for_translation():
    f = directed_fitnesses(forward=-2.0, left=0.5, yaw_change=1.0, energy=1000.0, k=1000.0,
                           turn_translation_weight=1.0)
    assert f["forwards"] == 0.0 and f["backwards"] == pytest.approx(2.0 / 2000)
    assert f["sideways_left"] == pytest.approx(0.5 / 2000) and f["sideways_right"] == 0.0
    assert f["turn_left"] == 0.0  # 1 rad of turn, charged 2.06 rad for walking 2.06 m
    on_the_spot = directed_fitnesses(0.1, 0.0, 1.0, 1000.0, 1000.0, 1.0)
    assert on_the_spot["turn_left"] == pytest.approx(0.9 / 2000) and on_the_spot["turn_right"] == 0.0
    assert set(DIRECTED_FITNESSES) <= set(FITNESSES)


def _arms_and_hips_twist(seconds):
    """A standing body swinging one arm forward and the other back (hips the other way): the
    reaction turns the pelvis about the vertical before the body falls."""
    a = np.zeros((int(seconds * 60), 20))
    a[:, MOTOR_NAMES.index("left_shoulder_flexion")], a[:, MOTOR_NAMES.index("right_shoulder_flexion")] = 1.0, -1.0
    a[:, MOTOR_NAMES.index("left_hip_flexion")], a[:, MOTOR_NAMES.index("right_hip_flexion")] = -0.5, 0.5
    return a


@pytest.mark.parametrize("engine, seconds", [("pybullet", 0.5), ("mujoco", 0.5)])
def test_a_mirrored_action_swaps_turn_left_with_turn_right_and_left_with_right(engine, seconds):
    """Over the first half second the motion is still a mirror image: later Bullet's
    left-before-right solver order breaks the symmetry (tests/test_body.py)."""
    env = gym.make("HumanoidCrawl-v0", engine=engine, start_time=0.1, turn_translation_weight=0.1,
                   heading_window=0.0).unwrapped  # a half-second twist, no gait cycle to average over
    actions = _arms_and_hips_twist(seconds)
    env.reset(seed=0)
    _, plain = env.play(actions)
    env.reset(seed=0)
    _, mirrored = env.play(mirror_action(actions))
    env.close()
    assert plain["turn_left"] > 0.0 == plain["turn_right"]
    assert mirrored["turn_right"] == pytest.approx(plain["turn_left"], rel=0.05) and mirrored["turn_left"] == 0.0
    assert mirrored["sideways_right"] == pytest.approx(plain["sideways_left"], rel=0.05, abs=1e-9)
    assert mirrored["sideways_left"] == pytest.approx(plain["sideways_right"], rel=0.05, abs=1e-9)
    assert mirrored["forwards"] == pytest.approx(plain["forwards"], rel=0.05, abs=1e-9)
    assert abs(plain["yaw_change"]) > 0.005  # it really turned


@pytest.mark.parametrize("engine", ["pybullet", "mujoco"])
def test_the_limp_body_falls_on_its_back_so_it_goes_backwards_in_its_own_frame(engine):
    env = gym.make("HumanoidCrawl-v0", engine=engine, start_time=0.1).unwrapped
    env.reset(seed=0)
    _, m = env.play(np.zeros((120, 20)))
    env.close()
    assert m["body_forward"] < -0.3  # m: the centre of mass lands behind where the body faced
    assert m["backwards"] > 0.0 == m["forwards"]
    assert m["backwards"] > m["sideways_left"] + m["sideways_right"]


class _Twist(OpenLoopController):
    kind = "test_directed_twist"

    def actions(self, times):
        return _arms_and_hips_twist(len(times) / 60)

    def to_dict(self):
        return {}

    @classmethod
    def from_dict(cls, d):
        return cls()


@pytest.mark.parametrize("fitness", DIRECTED_FITNESSES)
def test_every_directed_fitness_is_the_problem_fitness_deterministic_and_as_step_by_step(fitness):
    problem = Problem(episode_seconds=1.0, env_kwargs={"start_time": 0.2}, fitness=fitness)
    env = problem.make_env()
    results = [rollout(env, _Twist(), problem, seed=0) for _ in range(2)]
    assert results[0] == results[1]  # bit-identical
    base = env.unwrapped
    base.reset(seed=0)
    for action in _arms_and_hips_twist(1.0):
        _, _, _, _, info = base.step(action)
    env.close()
    assert results[0].fitness == info[fitness]  # play() and step() agree, bit for bit


def test_fitness_forwards_is_plumbed_through_the_command_line_and_recorded(tmp_path):
    out = subprocess.run([sys.executable, "-m", "optimizers.common.cli", "run", "random_search", "--fitness",
                          "turn_right", "--budget", "4", "--episode-seconds", "1", "--env-kw", "start_time=0.2",
                          "--evaluator", "serial", "--option", "batch_size=4", "--out", str(tmp_path / "r"),
                          "--no-progress"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert json.loads((tmp_path / "r" / "run.json").read_text())["problem"]["fitness"] == "turn_right"
    best = json.loads((tmp_path / "r" / "best.json").read_text())
    assert best["result"]["fitness"] >= 0.0


def test_the_muscle_body_scores_the_directed_objectives_over_its_metabolic_energy():
    """Issue 49's muscle body: the objectives read the pelvis and the centre of mass, so they hold
    with one excitation per muscle, over the metabolic energy (J) and its k; play() and step() agree."""
    pytest.importorskip("mujoco")
    env = gym.make("HumanoidCrawl-v0", engine="mujoco", actuation="muscle", start_time=0.1).unwrapped
    excitations = np.full((60, NUM_MUSCLES), 0.3)
    env.reset(seed=0)
    _, played = env.play(excitations)
    env.reset(seed=0)
    for row in excitations:
        _, _, _, _, info = env.step(row)
    env.close()
    assert played["energy"] == played["metabolic_energy"] > 0
    for name in DIRECTED_FITNESSES:
        assert played[name] == info[name] >= 0.0
    progress = max(0.0, played["body_forward"]) / (played["energy"] + env.efficiency_k)
    assert played["forwards"] == pytest.approx(progress)
