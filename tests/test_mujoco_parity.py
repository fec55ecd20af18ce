"""The same body in two engines (issue 14): PyBullet's URDF and MuJoCo's MJCF move alike.

Tolerances and why:
- standing centre of mass: 1e-6 m, the MJCF's numbers being written to 6 significant digits;
- free fall and one joint under torque: PyBullet gives every multibody link a velocity damping
  of 0.04 x (1 + |v|) per second (linear and angular) by default, which MuJoCo has not; the
  MJCF's joints have a cubic damper instead, its stand-in for Bullet's cap on joint speed
  (:mod:`humanoid_crawl_env.anthropometry`). With both switched off the engines agree to 1e-5
  (both step semi-implicit Euler); with both on, as the env runs, the body falls 2.7 cm less in
  0.5 s in PyBullet (1.209 m against 1.236; the damper does not act on a fall) and the joints
  turn within 3 %: these tests pin both facts;
- joint limits are left out of the torque test (a hard limit in Bullet, a soft constraint in
  MuJoCo: they differ by design), and so are contacts (a welded pelvis counts as the world
  in MuJoCo, whose parent-child filter then no longer applies to it).
"""

from __future__ import annotations

import numpy as np
import pybullet as p
import pytest

from humanoid_crawl_env.anthropometry import STANDING_PELVIS_HEIGHT, URDF_PATH
from humanoid_crawl_env.body import MOTOR_NAMES

mujoco = pytest.importorskip("mujoco", reason="mujoco is not installed (it is in the test install: pip install '.[test]')")
from humanoid_crawl_env.mujoco_twin import build_model, whole_body_com  # noqa: E402

DT, STEPS = 1 / 240, 120  # 0.5 s at the env's physics rate
G = 9.81


class Bullet:
    """The URDF body in a PyBullet world like the env's, but with no ground."""

    def __init__(self, *, fixed_base: bool = False, gravity: bool = True, damping: bool = True) -> None:
        self.c = p.connect(p.DIRECT)
        p.setPhysicsEngineParameter(fixedTimeStep=DT, physicsClientId=self.c)
        p.setGravity(0, 0, -G if gravity else 0.0, physicsClientId=self.c)
        self.body = p.loadURDF(str(URDF_PATH), [0, 0, STANDING_PELVIS_HEIGHT + 0.005], useFixedBase=fixed_base,
                               flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=self.c)
        self.n = p.getNumJoints(self.body, physicsClientId=self.c)
        p.setJointMotorControlArray(self.body, list(range(self.n)), p.VELOCITY_CONTROL, forces=[0.0] * self.n,
                                    physicsClientId=self.c)
        if not damping:
            for link in range(-1, self.n):
                p.changeDynamics(self.body, link, linearDamping=0.0, angularDamping=0.0, physicsClientId=self.c)
        self.masses = [p.getDynamicsInfo(self.body, i, physicsClientId=self.c)[0] for i in range(-1, self.n)]

    def step(self, torques: list[float], steps: int) -> None:
        for _ in range(steps):
            p.setJointMotorControlArray(self.body, list(range(self.n)), p.TORQUE_CONTROL, forces=torques,
                                        physicsClientId=self.c)
            p.stepSimulation(physicsClientId=self.c)

    def com(self) -> np.ndarray:
        links = p.getLinkStates(self.body, list(range(self.n)), computeForwardKinematics=1, physicsClientId=self.c)
        base = p.getBasePositionAndOrientation(self.body, physicsClientId=self.c)[0]
        return np.average(np.array([base] + [s[0] for s in links]), axis=0, weights=self.masses)

    def angles(self) -> np.ndarray:
        return np.array([s[0] for s in p.getJointStates(self.body, list(range(self.n)), physicsClientId=self.c)])

    def close(self) -> None:
        p.disconnect(self.c)


def test_the_standing_body_has_one_centre_of_mass():
    bullet = Bullet()
    model = build_model()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(whole_body_com(model, data), bullet.com(), atol=1e-6)
    assert model.body_mass.sum() == pytest.approx(sum(bullet.masses), abs=1e-6)
    bullet.close()


@pytest.mark.parametrize("damping", [False, True])
def test_free_fall(damping):
    """0.5 s of free fall, no ground: semi-implicit Euler in MuJoCo and in Bullet undamped;
    Bullet's default damping holds the body back by 2.7 cm."""
    falls = -G * DT * DT * STEPS * (STEPS + 1) / 2  # z after n semi-implicit Euler steps from rest
    model = build_model(floor=False)
    data = mujoco.MjData(model)
    start = whole_body_com(model, data)
    for _ in range(STEPS):
        mujoco.mj_step(model, data)
    assert whole_body_com(model, data)[2] - start[2] == pytest.approx(falls, abs=1e-5)
    bullet = Bullet(damping=damping)
    start = bullet.com()
    bullet.step([0.0] * bullet.n, STEPS)
    fell = bullet.com()[2] - start[2]
    if damping:
        assert 0.02 < fell - falls < 0.035  # measured 0.0274
    else:
        assert fell == pytest.approx(falls, abs=1e-9)
    bullet.close()


@pytest.mark.parametrize("damping", [False, True])
def test_one_joint_under_constant_torque_moves_the_whole_chain_alike(damping):
    """Base welded, no gravity, no contacts: 0.1 N·m on the left elbow for 0.5 s. The elbow
    turns about 1 rad and, by reaction, the shoulder and wrist too; every one of the 20 angles
    agrees between the engines (no limit is reached). Undamped: Bullet without its link damping,
    MuJoCo without the joints' cubic damper (the MJCF's stand-in for Bullet's speed cap), to 1e-5
    rad (measured 1.9e-6). As the env runs them, both damped: to 3 % (measured: 0.16 % at the
    elbow, 2.2 % at the wrist it swings, the largest; the damper resists the wrist's few rad/s with
    2e-3 N·m, a fiftieth of this test's 0.1 N·m and nothing beside a motor's 50)."""
    torques = [0.0] * len(MOTOR_NAMES)
    torques[MOTOR_NAMES.index("left_elbow_flexion")] = 0.1
    model = build_model(fixed_base=True, gravity=False, floor=False, contacts=False)
    if not damping:
        model.dof_dampingpoly[:] = 0.0
    data = mujoco.MjData(model)
    data.ctrl[:] = torques
    for _ in range(STEPS):
        mujoco.mj_step(model, data)
    bullet = Bullet(fixed_base=True, gravity=False, damping=damping)
    bullet.step(torques, STEPS)
    ours, theirs = bullet.angles(), data.qpos.copy()
    elbow = MOTOR_NAMES.index("left_elbow_flexion")
    assert 0.9 < theirs[elbow] < 1.1
    moved = np.abs(theirs) > 1e-3
    lower, upper = model.jnt_range[moved, 0], model.jnt_range[moved, 1]
    assert moved.sum() >= 3 and np.all((theirs[moved] > lower + 1e-3) & (theirs[moved] < upper - 1e-3))
    if damping:
        np.testing.assert_allclose(ours, theirs, rtol=0.03, atol=2e-3)
        assert ours[elbow] == pytest.approx(theirs[elbow], rel=0.005)
    else:
        np.testing.assert_allclose(ours, theirs, atol=1e-5)
    bullet.close()


def test_with_no_torque_both_bodies_fall_back_and_come_to_rest_alike():
    """5 s of zero torque from standing: both engines' bodies fall backwards and lie still, the
    centres of mass within 3.5 cm of each other (measured: PyBullet at x -0.588, z 0.157;
    MuJoCo at x -0.547, z 0.146). The poses differ in detail (the pelvis ends 89 degrees back
    in PyBullet, 60 in MuJoCo; PyBullet's fall drifts 5 cm sideways, MuJoCo's stays in the
    mirror plane): contact is where the engines differ most (a soft contact model in MuJoCo)."""
    import gymnasium as gym

    ends = {}
    for engine in ("pybullet", "mujoco"):
        env = gym.make("humanoid_crawl_env:HumanoidCrawl-v0", engine=engine)
        env.reset(seed=0)
        coms = np.array([env.step(np.zeros(20, np.float32))[4]["com"] for _ in range(300)])
        env.close()
        assert coms[-1][0] < -0.4 and coms[-1][2] < 0.2  # fell backwards onto the ground
        assert np.abs(coms[-1] - coms[-30]).max() < 1e-3  # and lies still
        ends[engine] = coms[-1]
    assert abs(ends["pybullet"][0] - ends["mujoco"][0]) < 0.05
    assert abs(ends["pybullet"][2] - ends["mujoco"][2]) < 0.03


@pytest.mark.parametrize("motor", ["left_wrist_flexion", "left_ankle_dorsiflexion"])
def test_full_torque_on_a_light_segment_settles_near_bullets_speed_cap(motor):
    """Base welded, no gravity, contacts or joint limits: the default 50 N·m on the wrist (the
    0.42 kg hand) or the ankle alone for 1 s. Bullet caps a joint at 100 rad/s; the twin's cubic
    damper holds it near that (measured: 105 and 106 rad/s, the reaction turning the parent a
    little), and MuJoCo raises no warning. Without the damper the joint passes 500 rad/s within
    0.1 s, where a 1/240 s step turns the segment by radians, and MuJoCo's state is NaN by 0.25 s:
    the cause of the twin's blow-ups under bang-bang actions."""
    i = MOTOR_NAMES.index(motor)
    for damper in (True, False):
        model = build_model(fixed_base=True, gravity=False, floor=False, contacts=False)
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_LIMIT
        if not damper:
            model.dof_dampingpoly[:] = 0.0
        data = mujoco.MjData(model)
        data.ctrl[i] = 50.0
        for _ in range(240):
            mujoco.mj_step(model, data)
        warned = data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0
        if damper:
            assert np.isfinite(data.qvel).all() and not warned
            assert 95.0 < data.qvel[i] < 115.0 and np.abs(data.qvel).max() < 115.0
        else:
            assert warned and not np.isfinite(data.qpos).all()
