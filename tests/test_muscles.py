"""The muscle body (engine="mujoco", actuation="muscle"): checkers, geometry, symmetry, the MJCF
against the table, determinism, energy, and the refusals."""

import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from humanoid_crawl_env import MOTOR_NAMES
from humanoid_crawl_env.body import mirror_name, strengths
from humanoid_crawl_env.mujoco_twin import build_model
from humanoid_crawl_env.muscle_strength import (GAIT2392_FORCES, GAIT2392_SCALE, direction_torques, force_sources,
                                                muscle_peak_forces)
from humanoid_crawl_env.muscles import (BIARTICULAR_NAMES, FIBRE_RANGE, MAX_SHORTENING_VELOCITY,
                                        MUSCLE_ANTAGONIST_INDEX, MUSCLE_MIRROR_INDEX, MUSCLE_NAMES, MUSCLES,
                                        NUM_MUSCLES, geometry_mjcf, length_ranges, muscle_mjcf, second_moment_arms,
                                        standing_moment_arms)

ENV_ID = "humanoid_crawl_env:HumanoidCrawl-v0"


def muscle_env(**kwargs):
    return gym.make(ENV_ID, engine="mujoco", actuation="muscle", **kwargs)


def test_every_muscle_has_an_antagonist_on_every_degree_of_freedom():
    for motor in MOTOR_NAMES:
        signs = sorted(m.sign for m in MUSCLES if m.motor == motor and m.second is None)
        assert signs == [-1, 1], motor
    assert NUM_MUSCLES == 2 * len(MOTOR_NAMES) + len(BIARTICULAR_NAMES) == len(set(MUSCLE_NAMES))
    for m in MUSCLES:  # each muscle's antagonist turns its (first) joint the other way, on its side
        antagonist = MUSCLES[MUSCLE_ANTAGONIST_INDEX[m.index]]
        assert antagonist.name.split("_")[0] == m.name.split("_")[0] or m.motor.split("_")[0] not in ("left", "right")
        assert any(motor == other and sign == -s for motor, s in m.spans for other, sign in antagonist.spans), m.name


def test_the_biarticular_muscles_span_the_joints_the_cited_model_has_them_span():
    spans = {m.name: m.spans for m in MUSCLES if m.second is not None}
    for side in ("left", "right"):
        assert spans[f"{side}_rectus_femoris"] == ((f"{side}_hip_flexion", 1), (f"{side}_knee_flexion", -1))
        assert spans[f"{side}_hamstrings"] == ((f"{side}_hip_flexion", -1), (f"{side}_knee_flexion", 1))
        assert spans[f"{side}_gastrocnemius"] == ((f"{side}_knee_flexion", 1), (f"{side}_ankle_dorsiflexion", -1))
    assert len(spans) == 6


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


@pytest.mark.parametrize("preset, fibres", [("gait2392", "swept"), ("joint_strength", "swept"),
                                            ("gait2392", "myoleg")])
def test_every_tendon_shortens_when_its_muscle_pulls(preset, fibres):
    """Each muscle alone, fully excited, on the body hung by the pelvis without gravity or
    contacts, every joint it spans at the middle of its range (the knee and elbow stand at a
    limit): within 0.1 s its tendon is shorter and its joint has turned the muscle's way; a
    biarticular muscle's each joint in turn, the other held at its middle by a huge armature
    (else the faster hip swings the knee along by inertia). Under the swept fibres and MyoLeg's
    (gait2392's fail here: tests/test_muscle_fibres.py)."""
    from humanoid_crawl_env.muscle_fibres import mujoco_fibres

    model = build_model(240, fixed_base=True, gravity=False, contacts=False,
                        body_xml=muscle_mjcf(muscle_peak_forces(np.full(20, 50.0), False, preset),
                                             *mujoco_fibres(fibres)))
    data = mujoco.MjData(model)
    address = {motor: (model.jnt_qposadr[model.joint(motor).id], model.jnt_dofadr[model.joint(motor).id])
               for motor in MOTOR_NAMES}
    for m in MUSCLES:
        for motor, sign in m.spans:
            mujoco.mj_resetData(model, data)
            model.dof_armature[:] = 0.0
            middles = {}
            for spanned, _ in m.spans:
                middles[spanned] = float(np.mean(model.jnt_range[model.joint(spanned).id]))
                data.qpos[address[spanned][0]] = middles[spanned]
            mujoco.mj_forward(model, data)
            start = float(data.ten_length[m.index])
            data.ctrl[:] = 0.0
            data.ctrl[m.index] = 1.0
            for held in middles.keys() - {motor}:
                model.dof_armature[address[held][1]] = 1e6  # kg m^2: the held joint hardly turns
            for _ in range(24):
                mujoco.mj_step(model, data)
            assert data.ten_length[m.index] < start - 1e-3, (m.name, motor)
            assert sign * (data.qpos[address[motor][0]] - middles[motor]) > 0.01, (m.name, motor)
            for held in middles.keys() - {motor}:
                assert abs(data.qpos[address[held][0]] - middles[held]) < 1e-3, (m.name, held)


def _middle(model, motor, n=9):
    lo, hi = model.jnt_range[model.joint(motor).id]
    return np.linspace(lo + 0.25 * (hi - lo), hi - 0.25 * (hi - lo), n)


def test_moment_arms_keep_their_sign_over_each_joints_middle_and_equal_the_table_standing():
    """About every joint a muscle spans, over that joint's middle half (a biarticular muscle's:
    with its other joint at 0 and over that one's middle half too), pulling turns it the muscle's
    way; standing, the arm is the table's."""
    model = mujoco.MjModel.from_xml_string(geometry_mjcf())
    data = mujoco.MjData(model)

    def arm(m, motor, sign, angles):
        lengths = []
        for dq in (0.0, 1e-6):
            data.qpos[:] = model.qpos0
            for other, q in angles.items():
                data.qpos[model.jnt_qposadr[model.joint(other).id]] = q + (dq if other == motor else 0.0)
            mujoco.mj_fwdPosition(model, data)
            lengths.append(float(data.ten_length[m.index]))
        return -sign * (lengths[1] - lengths[0]) / 1e-6

    for m in MUSCLES:
        for k, (motor, sign) in enumerate(m.spans):
            others = [other for other, _ in m.spans if other != motor]
            for q in [0.0, *_middle(model, motor)]:
                for q_other in [0.0, *(_middle(model, others[0], 3) if others else [])]:
                    a = arm(m, motor, sign, {motor: q, **({others[0]: q_other} if others else {})})
                    assert a > 0.01, (m.name, motor, q, q_other)
            standing = arm(m, motor, sign, {motor: 0.0})
            table = standing_moment_arms() if k == 0 else second_moment_arms()
            assert standing == pytest.approx(table[m.index], rel=1e-3), m.name
            rule = m.moment_arm if k == 0 else m.second.moment_arm
            if m.name.split("_", 1)[-1] != "pectoralis_major":  # the one origin off the rule
                assert standing == pytest.approx(rule, rel=1e-3), m.name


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
        assert standing_moment_arms()[m.index] == pytest.approx(standing_moment_arms()[partner.index]), m.name
        if m.second is not None:  # a biarticular muscle's distal joint too
            assert partner.second.motor == mirror_name(m.second.motor), m.name
            assert second_moment_arms()[m.index] == pytest.approx(second_moment_arms()[partner.index]), m.name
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
    # the swept fibres' lengths here; the cited presets' against their tables: tests/test_muscle_fibres.py
    human = muscle_env(joint_strength="human", muscle_forces={"left_soleus": 4000.0}, muscle_fibres="swept").unwrapped
    model = human._model
    ranges = length_ranges()
    torques = direction_torques(strengths("human"), True)
    sources = force_sources({"left_soleus": 4000.0})
    for m in MUSCLES:
        actuator = model.actuator(m.name)
        assert model.tendon(actuator.trnid[0]).name == m.name
        if m.name == "left_soleus":
            force = 4000.0
        elif sources[m.index].startswith("gait2392 "):  # the cited model's muscles, summed and scaled
            names = sources[m.index].removeprefix("gait2392 ").split(",")[0].split(" + ")
            force = sum(GAIT2392_FORCES[n.removesuffix("_r").removesuffix("_l")] for n in names) * GAIT2392_SCALE
        else:  # the human peak of its direction over its standing moment arm
            force = torques[m.motor, m.sign] / standing_moment_arms()[m.index]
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
    vasti = human.muscle_forces[MUSCLE_NAMES.index("right_vasti")]
    assert vasti == pytest.approx((1294 + 1365 + 1871) * (70 / 75.16) ** (2 / 3))  # gait2392's three vasti, scaled
    brachialis = sources[MUSCLE_NAMES.index("left_brachialis")]
    assert brachialis == "joint strength over the moment arm (no gait2392 counterpart)"


def _standing_arm(model, data, muscle, motor):
    lengths = []
    for dq in (-1e-6, 1e-6):
        data.qpos[:] = model.qpos0
        data.qpos[model.jnt_qposadr[model.joint(motor).id]] = dq
        mujoco.mj_fwdPosition(model, data)
        lengths.append(float(data.ten_length[muscle]))
    return -(lengths[1] - lengths[0]) / 2e-6


@pytest.mark.parametrize("joint_strength", ["human", 50.0])
def test_joint_strength_forces_make_each_joint_direction_exactly_its_strength_standing(joint_strength):
    """Under muscle_forces="joint_strength" the muscles of each joint direction (its monoarticular
    muscle and the biarticular ones that share it), all at their peak force, make that
    direction's joint strength at the standing pose: the torque body's, joint by joint."""
    env = muscle_env(joint_strength=joint_strength, muscle_forces="joint_strength").unwrapped
    model, data = env._model, mujoco.MjData(env._model)
    torques = direction_torques(env.strength, joint_strength == "human")
    made: dict = {}
    for m in MUSCLES:
        for motor, sign in m.spans:
            arm = sign * _standing_arm(model, data, m.index, motor)
            made[motor, sign] = made.get((motor, sign), 0.0) + env.muscle_forces[m.index] * arm
    assert made.keys() == torques.keys()
    for key, torque in torques.items():
        assert made[key] == pytest.approx(torque, rel=1e-3), key
    for name in BIARTICULAR_NAMES:  # every biarticular muscle has a share, the monoarticular ones keep the rest
        assert 0.0 < env.muscle_forces[MUSCLE_NAMES.index(name)]
    assert env.muscle_forces.min() > 0.0
    env.close()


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
    ({"engine": "mujoco", "actuation": "muscle", "muscle_forces": "gait2393"},
     "muscle_forces must be None, one of 'gait2392', 'joint_strength' or {muscle name: N}; got 'gait2393'"),
])
def test_refusals_name_the_accepted_values(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gym.make(ENV_ID, **kwargs)


def test_a_muscle_action_of_the_wrong_size_is_refused():
    env = muscle_env()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"Expected \(46,\), found \(20,\): the action has one value per muscle"):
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


def test_the_manuals_force_table_is_the_codes():
    """docs/mujoco.md tabulates every muscle's forces (left side and mid-line) under both presets
    with joint_strength="human": the numbers a reader takes from it are the env's."""
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "mujoco.md").read_text()
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 6 and cells[0].startswith("`") and cells[4].replace(",", "").isdigit():
            rows[cells[0].strip("`")] = (float(cells[4].replace(",", "")), float(cells[5].replace(",", "")))
    default = muscle_peak_forces(strengths("human"), True)
    shared = muscle_peak_forces(strengths("human"), True, "joint_strength")
    midline = [m for m in MUSCLES if not m.motor.startswith(("left_", "right_"))]  # named with their side
    left = [m for m in MUSCLES if m.motor.startswith("left_")]  # named without it
    expected = {m.name: (default[m.index], shared[m.index]) for m in midline}
    expected |= {m.name.removeprefix("left_"): (default[m.index], shared[m.index]) for m in left}
    assert rows.keys() == expected.keys()
    for name, (a, b) in rows.items():
        assert (a, b) == (round(expected[name][0]), round(expected[name][1])), name


def test_run_states_the_muscle_bodys_energy_in_joules(tmp_path, capsys):
    """``run``'s closing line gives the best's energy in the unit of the body's energy: J, the
    metabolic cost, on the muscle body (not the torque body's N·m·s)."""
    from optimizers.common.cli import main

    code = main(["run", "ga", "--budget", "16", "--episode-seconds", "2", "--env-kw", "start_time=0.5",
                 "--env-kw", "engine=mujoco", "--env-kw", "actuation=muscle", "--evaluator", "serial",
                 "--option", "population_size=4", "--option", "survivors=2", "--option", "offspring_per_survivor=1",
                 "--no-progress", "--out", str(tmp_path / "run")])
    assert code == 0
    line = capsys.readouterr().out.strip().splitlines()[-1]
    assert line.startswith("ga seed 0: best ") and " J) after 16 sim s" in line, line
