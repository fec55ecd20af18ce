"""The humanoid of §2.1: counts, proportions, the joint table and its mirror."""

import numpy as np
import pybullet as p
import pytest

from humanoid_crawl_env import MIRROR_INDEX, MIRROR_SIGN, MOTOR_NAMES, MOTORS, mirror_action
from humanoid_crawl_env.anthropometry import JOINTS, URDF_PATH, build_urdf
from humanoid_crawl_env.body import Humanoid, strengths


@pytest.fixture
def humanoid():
    client = p.connect(p.DIRECT)
    yield Humanoid(client, friction=0.8)
    p.disconnect(client)


def test_shipped_urdf_is_the_generated_one():
    assert URDF_PATH.read_text() == build_urdf(), "run: python -m humanoid_crawl_env.anthropometry"


def test_counts_capsules_bodies_joints_and_motors(humanoid):
    c = humanoid.client
    links = range(-1, p.getNumJoints(humanoid.body, physicsClientId=c))
    shapes = {i: p.getCollisionShapeData(humanoid.body, i, physicsClientId=c) for i in links}
    capsules = [s for per_link in shapes.values() for s in per_link if s[2] == p.GEOM_CAPSULE]
    bodies = [i for i, s in shapes.items() if s]
    assert len(capsules) == 16
    assert len(bodies) == 15
    assert max(len(s) for s in shapes.values()) == 2  # one body (the chest) carries two
    kinds = [j.kind for j in JOINTS]
    assert (len(JOINTS), kinds.count("hinge-2"), kinds.count("hinge")) == (14, 6, 8)
    revolute = [i for i in links if i >= 0 and
                p.getJointInfo(humanoid.body, i, physicsClientId=c)[2] == p.JOINT_REVOLUTE]
    assert len(revolute) == len(MOTORS) == 20


def test_human_proportions(humanoid):
    c = humanoid.client
    assert humanoid.total_mass == pytest.approx(70.0)
    boxes = [p.getAABB(humanoid.body, i, physicsClientId=c) for i in range(-1, 20)]
    height = max(b[1][2] for b in boxes) - min(b[0][2] for b in boxes)
    assert height == pytest.approx(1.75, abs=0.02)


def test_motor_table_matches_urdf_and_limits(humanoid):
    for m in MOTORS:
        info = p.getJointInfo(humanoid.body, m.index, physicsClientId=humanoid.client)
        assert info[1].decode() == m.name
        assert info[8:10] == pytest.approx((m.lower, m.upper), abs=1e-5)
        assert info[13] == pytest.approx(m.axis)
        assert m.lower < 0 or m.name.endswith(("knee_flexion", "elbow_flexion"))


def test_mirror_table_pairs_left_with_right():
    assert np.array_equal(MIRROR_INDEX[MIRROR_INDEX], np.arange(20))
    for m in MOTORS:
        partner = MOTORS[MIRROR_INDEX[m.index]]
        assert partner.name == m.name.replace("left", "@").replace("right", "left").replace("@", "right")
        assert partner.kind == m.kind
    a = np.arange(20.0)
    assert np.array_equal(mirror_action(mirror_action(a)), a)
    assert set(MIRROR_SIGN[[MOTOR_NAMES.index("waist_lateral"), MOTOR_NAMES.index("neck_lateral")]]) == {-1}


def _left_right_coms(action, steps=15):
    """COM positions of the left links and of their right partners after ``steps`` control steps."""
    from humanoid_crawl_env import HumanoidCrawlEnv

    env = HumanoidCrawlEnv()
    env.reset()
    names = env.humanoid.link_names
    left = [i + 1 for i, n in enumerate(names) if n.startswith("left")]
    right = [names.index(names[i - 1].replace("left", "right")) + 1 for i in left]
    start = env.humanoid.link_com_positions()
    for _ in range(steps):
        env.step(action)
    com = env.humanoid.link_com_positions()
    env.close()
    return np.abs(com - start).max(), com[left], com[right]


def test_mirrored_action_drives_the_mirror_image_motion():
    """A left/right-symmetric action gives a motion symmetric about the mid-plane y = 0.

    Over 0.25 s only: Bullet's solver visits left before right, so round-off breaks the
    symmetry and the chaotic fall amplifies it later (to ~1e-4 m here)."""
    pattern = np.random.default_rng(3).uniform(-1, 1, (20,))
    symmetric = 0.5 * (pattern + mirror_action(pattern))
    moved, left, right = _left_right_coms(symmetric)
    assert moved > 0.3  # metres: the limbs really moved
    np.testing.assert_allclose(left, right * np.array([1, -1, 1]), atol=2e-3)
    moved, left, right = _left_right_coms(pattern)  # and an asymmetric action is not symmetric
    assert np.abs(left - right * np.array([1, -1, 1])).max() > 0.1


def test_strengths_from_number_sequence_and_names():
    assert np.array_equal(strengths(50.0), np.full(20, 50.0))
    assert np.array_equal(strengths(list(range(20))), np.arange(20.0))
    by_joint = strengths({"left_knee": 200.0, "neck_lateral": 10.0})
    assert by_joint[MOTOR_NAMES.index("left_knee_flexion")] == 200.0
    assert by_joint[MOTOR_NAMES.index("neck_lateral")] == 10.0
    assert by_joint[MOTOR_NAMES.index("neck_flexion")] == 50.0  # the default


@pytest.mark.parametrize("bad, message", [
    ({"left_tail": 1.0}, "unknown joint or motor 'left_tail'"),
    ([1.0, 2.0], "shape"),
    (-5.0, ">= 0"),
    (float("nan"), "finite"),
])
def test_strengths_reject_bad_input_clearly(bad, message):
    with pytest.raises(ValueError, match=message):
        strengths(bad)
