"""The MuJoCo twin's body (assets/humanoid.xml) against the URDF: both from one segment table,
they must agree on every mass, inertia, capsule, joint axis, origin, limit and motor."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from humanoid_crawl_env.anthropometry import (CROSS_LINK_MASS, CROSS_LINK_MOMENT, JOINTS, MASS_KG, MJCF_PATH,
                                              URDF_PATH, build_mjcf)
from humanoid_crawl_env.body import MOTOR_NAMES

mujoco = pytest.importorskip("mujoco", reason="mujoco is not installed (it is in the test install: pip install '.[test]')")


@pytest.fixture(scope="module")
def model():
    return mujoco.MjModel.from_xml_path(str(MJCF_PATH))


@pytest.fixture(scope="module")
def urdf():
    root = ET.parse(URDF_PATH).getroot()
    links = {link.get("name"): link for link in root.iter("link")}
    joints = [j for j in root.iter("joint")]
    return links, joints


def _floats(text: str) -> np.ndarray:
    return np.array([float(x) for x in text.split()])


def test_shipped_mjcf_is_the_generated_one():
    assert MJCF_PATH.read_text() == build_mjcf(), "run: python -m humanoid_crawl_env.anthropometry"


HINGE2_CHILDREN = {j.child for j in JOINTS if j.kind == "hinge-2"}


def _segments(model, links):
    """(name, URDF link, MuJoCo body id) of every segment (the URDF's cross links have no body)."""
    for name, link in links.items():
        if not name.endswith("_cross"):
            body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
            assert body >= 0, name
            yield name, link, body


def test_every_mass_agrees_and_the_cross_links_go_to_their_child(model, urdf):
    links, _ = urdf
    for name, link, body in _segments(model, links):
        urdf_mass = float(link.find("inertial/mass").get("value"))
        expected = urdf_mass + (CROSS_LINK_MASS if name in HINGE2_CHILDREN else 0.0)
        assert model.body_mass[body] == pytest.approx(expected, abs=1e-6), name
    total_urdf = sum(float(link.find("inertial/mass").get("value")) for link in links.values())
    assert total_urdf == pytest.approx(MASS_KG) and model.body_mass.sum() == pytest.approx(MASS_KG)
    assert model.nbody == 1 + 15  # the world and the 15 segments: no cross links


def test_inertia_agrees_where_no_cross_link_was_lumped(model, urdf):
    links, _ = urdf
    for name, link, body in _segments(model, links):
        inertia = link.find("inertial/inertia")
        moments = np.array([float(inertia.get(k)) for k in ("ixx", "iyy", "izz")])
        com = _floats(link.find("inertial/origin").get("xyz"))
        if name in HINGE2_CHILDREN:
            # the cross link's point mass at the joint centre, by the parallel-axis theorem, and its own moments
            m = float(link.find("inertial/mass").get("value"))
            new_com = m * com / (m + CROSS_LINK_MASS)
            d_seg, d_cross = com - new_com, -new_com
            moments = moments + m * (d_seg @ d_seg - d_seg ** 2) + CROSS_LINK_MASS * (d_cross @ d_cross - d_cross ** 2) \
                + CROSS_LINK_MOMENT
            com = new_com
        np.testing.assert_allclose(model.body_ipos[body], com, atol=2e-6, err_msg=name)
        np.testing.assert_allclose(model.body_iquat[body], [1, 0, 0, 0], atol=1e-12, err_msg=name)  # axes as given
        np.testing.assert_allclose(model.body_inertia[body], moments, rtol=2e-5, err_msg=name)


def test_every_capsule_agrees(model, urdf):
    links, _ = urdf
    for name, link in links.items():
        shapes = link.findall("collision")
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == body]
        assert len(geoms) == len(shapes), name
        for g, shape in zip(geoms, shapes):
            capsule = shape.find("geometry/capsule")
            assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE
            assert model.geom_size[g][0] == pytest.approx(float(capsule.get("radius")), abs=1e-9)
            assert 2 * model.geom_size[g][1] == pytest.approx(float(capsule.get("length")), abs=1e-6)
            np.testing.assert_allclose(model.geom_pos[g], _floats(shape.find("origin").get("xyz")), atol=1e-6)
            # the capsule's long axis (its z), from the URDF's rpy and from MuJoCo's quaternion, up to sign
            urdf_axis = _rpy_matrix(_floats(shape.find("origin").get("rpy", "0 0 0"))) @ [0.0, 0.0, 1.0]
            mat = np.zeros(9)
            mujoco.mju_quat2Mat(mat, model.geom_quat[g])
            mujoco_axis = mat.reshape(3, 3) @ [0.0, 0.0, 1.0]
            assert abs(urdf_axis @ mujoco_axis) == pytest.approx(1.0, abs=1e-9), name


def _rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    (cr, cp, cy), (sr, sp, sy) = np.cos(rpy), np.sin(rpy)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def test_every_joint_axis_origin_limit_and_motor_agrees(model, urdf):
    _, joints = urdf
    revolute = [j for j in joints if j.get("type") == "revolute"]
    assert [j.get("name") for j in revolute] == list(MOTOR_NAMES)
    assert model.njnt == 1 + 20 and model.nu == 20
    assert [model.actuator(i).name for i in range(model.nu)] == list(MOTOR_NAMES)
    for i, j in enumerate(revolute):
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j.get("name"))
        assert model.jnt_type[jid] == mujoco.mjtJoint.mjJNT_HINGE
        np.testing.assert_allclose(model.jnt_axis[jid], _floats(j.find("axis").get("xyz")), atol=1e-12)
        limit = j.find("limit")
        assert model.jnt_limited[jid]
        np.testing.assert_allclose(model.jnt_range[jid], [float(limit.get("lower")), float(limit.get("upper"))],
                                   atol=1e-6)
        assert model.actuator_trnid[i][0] == jid and model.actuator_gear[i][0] == 1.0
        child = j.find("child").get("link")
        if not child.endswith("_cross"):  # a hinge-2's second axis: the body's origin is the first's
            body = model.jnt_bodyid[jid]
            parent = j.find("parent").get("link")
            origin = _floats(j.find("origin").get("xyz"))
            if parent.endswith("_cross"):  # the first axis's origin, from the joint into the cross link
                origin = _floats(next(x for x in revolute if x.find("child").get("link") == parent)
                                 .find("origin").get("xyz"))
            np.testing.assert_allclose(model.body_pos[body], origin, atol=1e-6, err_msg=child)


def test_a_hinge_2_turns_its_second_axis_with_the_first_as_the_cross_link_does(model):
    """Shoulder flexion by 90 degrees carries the abduction axis with it, in both engines' sense."""
    data = mujoco.MjData(model)
    flexion = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "left_shoulder_flexion")
    abduction = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "left_shoulder_abduction")
    data.qpos[model.jnt_qposadr[flexion]] = np.pi / 2
    mujoco.mj_kinematics(model, data)
    axis_world = data.xaxis[abduction]
    # flexion about -y by 90 degrees takes +x (the abduction axis at rest) to +z
    np.testing.assert_allclose(axis_world, [0.0, 0.0, 1.0], atol=1e-9)


def test_every_hinge_has_the_speed_cap_damper_and_the_free_joint_none(model, urdf):
    """The one term the URDF has no line for: a cubic damper on every hinge that resists the
    default motor strength at Bullet's speed cap (also the URDF's velocity limit)."""
    from humanoid_crawl_env.anthropometry import CAP_TORQUE, JOINT_DAMPING_CUBIC, JOINT_SPEED_CAP
    from humanoid_crawl_env.body import DEFAULT_STRENGTH

    _, joints = urdf
    assert CAP_TORQUE == DEFAULT_STRENGTH
    assert {float(j.find("limit").get("velocity")) for j in joints if j.get("type") == "revolute"} == {JOINT_SPEED_CAP}
    assert JOINT_DAMPING_CUBIC * JOINT_SPEED_CAP**3 == pytest.approx(CAP_TORQUE)
    np.testing.assert_allclose(model.dof_dampingpoly[6:], [[0.0, JOINT_DAMPING_CUBIC]] * 20, rtol=1e-5)
    assert not model.dof_damping.any() and not model.dof_dampingpoly[:6].any()
