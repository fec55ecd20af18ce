"""The muscle body (engine="mujoco", actuation="muscle"): checkers, geometry, symmetry, the MJCF
against the table, determinism, energy, and the refusals."""

import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from humanoid_crawl_env import MOTOR_NAMES
from humanoid_crawl_env.human_strength import HUMAN_PEAK_TORQUES
from humanoid_crawl_env.mujoco_twin import build_model
from humanoid_crawl_env.muscles import (FIBRE_RANGE, MAX_SHORTENING_VELOCITY, MUSCLE_MIRROR_INDEX, MUSCLE_NAMES,
                                        MUSCLES, NUM_MUSCLES, geometry_mjcf, length_ranges, muscle_mjcf, peak_forces,
                                        peak_torques, standing_moment_arms)

ENV_ID = "humanoid_crawl_env:HumanoidCrawl-v0"


def muscle_env(**kwargs):
    return gym.make(ENV_ID, engine="mujoco", actuation="muscle", **kwargs)


def test_every_muscle_has_an_antagonist_on_every_degree_of_freedom():
    for motor in MOTOR_NAMES:
        signs = sorted(m.sign for m in MUSCLES if m.motor == motor)
        assert signs == [-1, 1], motor
    assert NUM_MUSCLES == 2 * len(MOTOR_NAMES) == len(set(MUSCLE_NAMES))


def test_passes_gymnasiums_and_sb3s_checkers():
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = muscle_env()
    assert env.action_space.shape == (NUM_MUSCLES,) and env.action_space.low.min() == 0.0
    assert env.observation_space.shape == (53 + 3 * NUM_MUSCLES,)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)
    env.close()


def test_every_tendon_shortens_when_its_muscle_pulls():
    """Each muscle alone, fully excited, on the body hung by the pelvis without gravity or
    contacts, its joint at the middle of its range (the knee and elbow stand at a limit): within
    0.1 s its tendon is shorter and its joint has turned the muscle's way."""
    model = build_model(240, fixed_base=True, gravity=False, contacts=False,
                        body_xml=muscle_mjcf(peak_forces(peak_torques(np.full(20, 50.0), False))))
    data = mujoco.MjData(model)
    for m in MUSCLES:
        joint = model.joint(m.motor).id
        address = model.jnt_qposadr[joint]
        mujoco.mj_resetData(model, data)
        data.qpos[address] = middle = float(np.mean(model.jnt_range[joint]))
        mujoco.mj_forward(model, data)
        start = float(data.ten_length[m.index])
        data.ctrl[:] = 0.0
        data.ctrl[m.index] = 1.0
        for _ in range(24):
            mujoco.mj_step(model, data)
        assert data.ten_length[m.index] < start - 1e-3, m.name
        assert m.sign * (data.qpos[address] - middle) > 0.01, m.name


def test_moment_arms_keep_their_sign_over_each_joints_middle_and_equal_the_table_standing():
    model = mujoco.MjModel.from_xml_string(geometry_mjcf())
    data = mujoco.MjData(model)
    for m in MUSCLES:
        joint = model.joint(m.motor).id
        lo, hi = model.jnt_range[joint]
        middle = np.linspace(lo + 0.25 * (hi - lo), hi - 0.25 * (hi - lo), 9)
        for q in [0.0, *middle]:
            lengths = []
            for dq in (0.0, 1e-6):
                data.qpos[:] = model.qpos0
                data.qpos[model.jnt_qposadr[joint]] = q + dq
                mujoco.mj_fwdPosition(model, data)
                lengths.append(float(data.ten_length[m.index]))
            arm = -m.sign * (lengths[1] - lengths[0]) / 1e-6
            assert arm > 0.01, (m.name, q)
            if q == 0.0:
                assert arm == pytest.approx(standing_moment_arms()[m.index], rel=1e-3), m.name
                if m.name.split("_", 1)[-1] != "pectoralis_major":  # the one origin off the rule
                    assert arm == pytest.approx(m.moment_arm, rel=1e-3), m.name


def test_left_and_right_muscles_mirror_each_other():
    model = muscle_env(joint_strength="human").unwrapped._model
    for m in MUSCLES:
        partner = MUSCLES[MUSCLE_MIRROR_INDEX[m.index]]
        if partner.index == m.index:
            continue
        assert np.allclose(m.origin, np.array(partner.origin) * (1, -1, 1)), m.name
        assert np.allclose(m.insertion, np.array(partner.insertion) * (1, -1, 1)), m.name
        assert model.actuator_gainprm[m.index, 2] == model.actuator_gainprm[partner.index, 2], m.name  # force
        assert np.allclose(model.actuator_lengthrange[m.index], model.actuator_lengthrange[partner.index]), m.name
    # and a mirrored excitation drives the mirror image of the motion
    env = muscle_env()
    rng = np.random.default_rng(0)
    excitation = rng.uniform(0, 1, NUM_MUSCLES).astype(np.float32)
    angles = []
    for e in (excitation, excitation[MUSCLE_MIRROR_INDEX]):
        obs, _ = env.reset(seed=0)
        for _ in range(20):
            obs, *_ = env.step(e)
        angles.append(obs[:20])
    from humanoid_crawl_env import mirror_action
    assert np.abs(angles[1] - mirror_action(angles[0])).max() < 0.05
    env.close()


def test_the_mjcf_matches_the_table():
    human = muscle_env(joint_strength="human", muscle_forces={"left_soleus": 4000.0}).unwrapped
    model = human._model
    ranges = length_ranges()
    for m in MUSCLES:
        actuator = model.actuator(m.name)
        assert model.tendon(actuator.trnid[0]).name == m.name
        peak = HUMAN_PEAK_TORQUES[m.motor].positive if m.sign > 0 else HUMAN_PEAK_TORQUES[m.motor].negative
        force = 4000.0 if m.name == "left_soleus" else peak / standing_moment_arms()[m.index]
        assert actuator.gainprm[2] == pytest.approx(force), m.name
        assert np.allclose(actuator.lengthrange, ranges[m.index]), m.name
        assert np.allclose(actuator.gainprm[:2], FIBRE_RANGE)
        assert actuator.gainprm[6] == MAX_SHORTENING_VELOCITY
        parent = model.site(f"{m.name}_origin")
        assert model.body(parent.bodyid[0]).name == m.parent
        assert np.allclose(parent.pos, m.origin)
        child = model.site(f"{m.name}_insertion")
        assert model.body(child.bodyid[0]).name == m.child
        assert np.allclose(child.pos, m.insertion)


def test_same_seed_same_trial_and_both_energies_in_info():
    runs = []
    for _ in range(2):
        env = muscle_env(start_noise=0.1)
        obs, _ = env.reset(seed=7)
        rng = np.random.default_rng(1)
        for _ in range(30):
            obs, reward, _, _, info = env.step(rng.uniform(0, 1, NUM_MUSCLES).astype(np.float32))
        runs.append((obs, reward, info))
        env.close()
    (o1, r1, i1), (o2, r2, i2) = runs
    assert np.array_equal(o1, o2) and r1 == r2 and i1["energy"] == i2["energy"]
    assert i1["energy"] == i1["metabolic_energy"] > 0.0  # J, the fitness's energy
    assert i1["mechanical_energy"] > 0.0  # N·m·s, the paper's measure of the muscles' joint torques
    assert i1["efficiency"] == pytest.approx(i1["distance"] / (i1["energy"] + 1000.0))
    activations = o1[53 + 2 * NUM_MUSCLES:]
    assert activations.min() >= 0.0 and activations.max() <= 1.0 and activations.max() > 0.1


def test_play_gives_what_step_gives():
    actions = np.random.default_rng(2).uniform(0, 1, (40, NUM_MUSCLES))
    env = muscle_env()
    env.reset(seed=0)
    for a in actions:
        _, _, _, _, info = env.step(a)
    env.reset(seed=0)
    _, measures = env.unwrapped.play(actions)
    assert measures["energy"] == info["energy"] and measures["mechanical_energy"] == info["mechanical_energy"]
    assert np.array_equal(measures["com"], info["com"])
    env.close()


@pytest.mark.parametrize("kwargs, message", [
    ({"engine": "pybullet", "actuation": "muscle"}, "actuation='muscle' needs engine='mujoco': PyBullet has no "
                                                    "muscle actuators"),
    ({"engine": "mujoco", "actuation": "muscles"}, "actuation must be one of 'torque', 'muscle'; got 'muscles'"),
    ({"engine": "mujoco", "actuation": "muscle", "muscle_forces": {"left_biceps": 500.0}},
     "muscle_forces: unknown muscle 'left_biceps'; the model's muscles: rectus_abdominis"),
    ({"engine": "mujoco", "actuation": "muscle", "muscle_forces": {"left_vasti": -5.0}},
     r"muscle_forces\['left_vasti'\] must be a number of N"),
    ({"engine": "mujoco", "muscle_forces": {"left_vasti": 500.0}}, "muscle_forces needs actuation='muscle'"),
])
def test_refusals_name_the_accepted_values(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gym.make(ENV_ID, **kwargs)


def test_a_muscle_action_of_the_wrong_size_is_refused():
    env = muscle_env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"Expected \(40,\), found \(20,\): the action has one value per muscle"):
        env.step(np.zeros(20))
    env.close()


def test_the_metabolic_tally_of_a_control_step_is_each_physics_steps_power_bit_for_bit():
    """The env tallies a control step's physics steps in one pass (``metabolic_powers``); each row
    must be what ``metabolic_power`` gives that step alone, shortening, lengthening and isometric."""
    from humanoid_crawl_env.muscles import metabolic_power, metabolic_powers, optimal_lengths

    rng = np.random.default_rng(5)
    acts = rng.uniform(0.0, 1.0, (16, NUM_MUSCLES))
    speeds = rng.normal(0.0, 0.5, (16, NUM_MUSCLES))
    speeds[3] = 0.0
    forces = rng.uniform(100.0, 3000.0, NUM_MUSCLES)
    max_speed = MAX_SHORTENING_VELOCITY * optimal_lengths()
    rows = metabolic_powers(acts, speeds, forces, max_speed)
    assert rows.tolist() == [metabolic_power(a, v, forces, max_speed) for a, v in zip(acts, speeds)]
    assert rows[3] == pytest.approx(0.054 * float(np.sum(acts[3] * forces * max_speed)))  # isometric: 5.4 %
