"""The muscles' fibre lengths (muscle_fibres=): the MJCF's L0 against gait2392's table scaled by
OpenSim's rule and MyoLeg's ranges over our swept ones, the tendons' sense and symmetry under the
cited lengths, determinism, the passive torques standing, the record a best.json keeps, the
refusals, and the range of motion that makes "myoleg" the default ("swept" the body's first)."""

import copy
import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from humanoid_crawl_env.body_record import body_mismatch, body_record
from humanoid_crawl_env.muscle_fibres import (DEFAULT_MUSCLE_FIBRES, FORCE_LENGTH_SUPPORT, GAIT2392_FIBRES,
                                              fibre_length_ranges, fibre_optimal_lengths, fibre_sources,
                                              force_length_supports)
from humanoid_crawl_env.muscle_reach import reach
from humanoid_crawl_env.muscle_strength import GAIT2392_FORCES
from humanoid_crawl_env.myoleg_ranges import MYOLEG_MUSCLES
from humanoid_crawl_env.muscles import (MUSCLE_MIRROR_INDEX, MUSCLE_NAMES, MUSCLES, NUM_MUSCLES, length_ranges,
                                        optimal_lengths, standing_lengths)

ENV_ID = "humanoid_crawl_env:HumanoidCrawl-v0"


def muscle_env(**kwargs):
    return gym.make(ENV_ID, engine="mujoco", actuation="muscle", **kwargs)


def _mujoco_L0(model):
    """MuJoCo's own optimal length of every actuator, by its formula (mju_muscleGain)."""
    spans = model.actuator_lengthrange[:, 1] - model.actuator_lengthrange[:, 0]
    return spans / (model.actuator_gainprm[:, 1] - model.actuator_gainprm[:, 0])


def _normalised(model, data, i):
    return model.actuator_gainprm[i, 0] + (data.actuator_length[i] - model.actuator_lengthrange[i, 0]) / _mujoco_L0(
        model)[i]


def test_the_mjcfs_optimal_lengths_are_gait2392s_fibre_shares_of_our_standing_tendons():
    """Under muscle_fibres="gait2392" each cited muscle's L0 in the compiled model is its
    counterparts' force-weighted share L_opt cos(a) / (L_opt cos(a) + L_s) of its standing
    tendon length, computed here from the table; the rest keep the swept L0; standing, every
    cited fibre is at its optimal length (normalised 1)."""
    env = muscle_env(muscle_fibres="gait2392").unwrapped
    model, data = env._model, mujoco.MjData(env._model)
    data.act[:] = 1.0  # fully active, at rest: MuJoCo's force is the peak force times FL(L)
    mujoco.mj_forward(model, data)
    L0 = _mujoco_L0(model)
    sources = fibre_sources("gait2392")
    cited = 0
    for m in MUSCLES:
        if sources[m.index].startswith("gait2392 "):
            cited += 1
            names = sources[m.index].removeprefix("gait2392 ").split(":")[0].split(" + ")
            keys = [n.removesuffix("_r").removesuffix("_l") for n in names]
            weights = [GAIT2392_FORCES[k] for k in keys]
            shares = [GAIT2392_FIBRES[k][0] * math.cos(GAIT2392_FIBRES[k][2])
                      / (GAIT2392_FIBRES[k][0] * math.cos(GAIT2392_FIBRES[k][2]) + GAIT2392_FIBRES[k][1]) for k in keys]
            share = sum(w * s for w, s in zip(weights, shares)) / sum(weights)
            assert L0[m.index] == pytest.approx(share * standing_lengths()[m.index], rel=1e-9), m.name
            assert _normalised(model, data, m.index) == pytest.approx(1.0, abs=1e-9), m.name
            assert data.actuator_force[m.index] == pytest.approx(-env.muscle_forces[m.index], rel=1e-9), m.name
            assert tuple(model.actuator_gainprm[m.index, :2]) == FORCE_LENGTH_SUPPORT
        else:
            assert L0[m.index] == pytest.approx(optimal_lengths()[m.index], rel=1e-9), m.name
    assert cited == 25  # 11 leg muscles a side, the erector spinae and both obliques
    assert np.allclose(L0, fibre_optimal_lengths("gait2392"), rtol=1e-9)
    vasti = MUSCLE_NAMES.index("left_vasti")  # the three vasti: about 38 % fibre
    assert 0.3 < L0[vasti] / standing_lengths()[vasti] < 0.45
    env.close()


def test_the_default_is_myoleg_and_swept_keeps_the_first_fibres_bit_for_bit():
    """An env made without muscle_fibres has MyoLeg's fibres (the same compiled gains as
    muscle_fibres="myoleg"), and "swept" still compiles the body's first lengths: each tendon's
    swept range as its lengthrange, so its L0 is that span over 0.3."""
    default, myoleg, swept = (muscle_env(**kw).unwrapped for kw in ({}, {"muscle_fibres": "myoleg"},
                                                                    {"muscle_fibres": "swept"}))
    assert DEFAULT_MUSCLE_FIBRES == "myoleg" and default.muscle_fibres == "myoleg"
    assert np.array_equal(default._model.actuator_gainprm, myoleg._model.actuator_gainprm)
    assert np.array_equal(swept._model.actuator_lengthrange, length_ranges())
    assert np.allclose(_mujoco_L0(swept._model), optimal_lengths(), rtol=1e-12)
    default.close(), myoleg.close(), swept.close()


@pytest.mark.parametrize("fibres", ["myoleg", "gait2392"])
def test_fibre_length_ranges_are_mujocos_normalised_lengths_with_the_body_at_the_sweep_ends(fibres):
    """fibre_length_ranges (what the manual's tables hold against the support) is the normalised
    length MuJoCo has with the body posed where each tendon is shortest and longest over its
    joints' grid: the pose's actuator_length, through the compiled model's own lengthrange and
    range, is the table's number at each end."""
    from humanoid_crawl_env import MOTOR_NAMES
    from humanoid_crawl_env.muscle_reach import hung_model

    model = hung_model(fibres)
    data = mujoco.MjData(model)
    table = fibre_length_ranges(fibres)
    L0 = _mujoco_L0(model)
    adr = {motor: model.jnt_qposadr[model.joint(motor).id] for motor in MOTOR_NAMES}

    def grid(motor):
        return np.linspace(*model.jnt_range[model.joint(motor).id], 41)

    for m in MUSCLES:
        poses = ([{m.motor: q} for q in grid(m.motor)] if m.second is None else
                 [{m.motor: q1, m.second.motor: q2} for q1 in grid(m.motor) for q2 in grid(m.second.motor)])
        lengths = []
        for pose in poses:
            data.qpos[:] = model.qpos0
            for motor, q in pose.items():
                data.qpos[adr[motor]] = q
            mujoco.mj_fwdPosition(model, data)
            lengths.append(float(data.actuator_length[m.index]))
        ends = np.array([min(lengths), max(lengths)])
        normalised = model.actuator_gainprm[m.index, 0] + (ends - model.actuator_lengthrange[m.index, 0]) / L0[m.index]
        assert normalised == pytest.approx(table[m.index], abs=1e-6), m.name
    assert np.allclose(fibre_length_ranges("swept"), (0.75, 1.05))


@pytest.mark.parametrize("forces, joint_strength", [(None, 50.0), ("joint_strength", 50.0),
                                                     ("joint_strength", "human")])
def test_standing_limp_no_joint_is_pulled_by_more_than_a_small_share_of_its_strength(forces, joint_strength):
    """All muscles off at the standing pose, the muscles' passive forces turn no joint by more
    than 7.5 % of the strength its muscles have that way standing (on the default body, on the
    body torque for torque with 50 N·m motors, and on experiments/four-bodies's muscles). Measured
    under the default myoleg fibres (the two sides' mean fits): at most 5.3 % (the knee); MyoLeg's
    right side's fits alone gave 9.3 to 12 % (25.4 N·m at the knee with the default forces)."""
    from humanoid_crawl_env.body import strengths
    from humanoid_crawl_env.muscle_reach import standing_passive_torques
    from humanoid_crawl_env.muscle_strength import muscle_peak_forces, standing_torques

    torques = standing_passive_torques("myoleg", forces, joint_strength)
    strength = standing_torques(muscle_peak_forces(strengths(joint_strength), joint_strength == "human", forces))
    for motor, torque in torques.items():
        pulled = 1 if torque > 0 else -1
        assert abs(torque) <= 0.075 * strength[motor, pulled], (motor, torque, strength[motor, pulled])
    assert torques["left_knee_flexion"] == pytest.approx(torques["right_knee_flexion"], rel=1e-9)


def test_myolegs_table_is_the_mean_of_its_two_sides_fits_whose_ranges_agree():
    """MyoLeg's left and right fits share their range and differ in force, lmin, lmax and fpmax
    (bfsh's fpmax 1.58 right, 0.92 left, as the cited file holds them); the preset takes the mean."""
    from humanoid_crawl_env.myoleg_ranges import MYOLEG_LEFT, MYOLEG_RIGHT

    assert MYOLEG_RIGHT.keys() == MYOLEG_LEFT.keys() == MYOLEG_MUSCLES.keys()
    for name in MYOLEG_MUSCLES:
        assert MYOLEG_RIGHT[name][:2] == MYOLEG_LEFT[name][:2], name
        assert np.allclose(MYOLEG_MUSCLES[name], np.add(MYOLEG_RIGHT[name], MYOLEG_LEFT[name]) / 2, rtol=1e-15)
    assert (MYOLEG_RIGHT["bfsh"][5], MYOLEG_LEFT["bfsh"][5]) == (1.58092, 0.922935)


def test_the_legs_fibres_against_a_persons_are_the_ratios_the_docs_quote():
    """L0 over gait2392's force-weighted optimal fibre length, over the leg's 22 muscles: swept 2.1
    to 17.2 times, myoleg 0.8 to 3.8 (gastrocnemius the most); myoleg's leg L0 6 to 31 cm, and the
    24 others keep the swept lengths, 23 to 87 cm."""
    from humanoid_crawl_env.muscle_fibres import human_fibre_ratios

    leg = np.array([source.startswith("MyoLeg ") for source in fibre_sources("myoleg")])
    assert leg.sum() == 22
    swept, myoleg = human_fibre_ratios("swept")[leg], human_fibre_ratios("myoleg")[leg]
    assert (round(swept.min(), 1), round(swept.max(), 1)) == (2.1, 17.2)
    assert (round(myoleg.min(), 1), round(myoleg.max(), 1)) == (0.8, 3.8)
    assert human_fibre_ratios("myoleg")[MUSCLE_NAMES.index("left_gastrocnemius")] == pytest.approx(myoleg.max())
    L0 = fibre_optimal_lengths("myoleg") * 100
    assert (round(L0[leg].min()), round(L0[leg].max())) == (6, 31)
    assert (round(L0[~leg].min()), round(L0[~leg].max())) == (23, 87)


def test_every_tendon_shortens_and_turns_its_joint_under_the_cited_fibres():
    """Each muscle alone, fully excited, on the hung body, from the standing pose (where every
    cited fibre is at its optimal length and no antagonist pulls passively; a joint that stands
    at its limit, the knee and elbow, 0.1 rad inside it): within 0.1 s its tendon is shorter and
    each joint it spans has turned its way (a biarticular muscle's joints in turn, the other
    held). Not from the middle of each range, as ``test_muscles.py`` has the swept fibres: there
    gait2392's antagonists' passive forces win (the erector spinae's at 30 degrees of waist
    flexion, say), one reason gait2392's lengths are not the default."""
    from humanoid_crawl_env import MOTOR_NAMES
    from humanoid_crawl_env.muscle_fibres import mujoco_ranges
    from humanoid_crawl_env.muscle_strength import muscle_peak_forces
    from humanoid_crawl_env.muscles import muscle_mjcf
    from humanoid_crawl_env.mujoco_twin import build_model

    model = build_model(240, fixed_base=True, gravity=False, contacts=False,
                        body_xml=muscle_mjcf(muscle_peak_forces(np.full(20, 50.0), False), *mujoco_ranges("gait2392")))
    data = mujoco.MjData(model)
    address = {motor: (model.jnt_qposadr[model.joint(motor).id], model.jnt_dofadr[model.joint(motor).id])
               for motor in MOTOR_NAMES}
    for m in MUSCLES:
        for motor, sign in m.spans:
            mujoco.mj_resetData(model, data)
            model.dof_armature[:] = 0.0
            starts = {}
            for spanned, _ in m.spans:
                lo, hi = model.jnt_range[model.joint(spanned).id]
                starts[spanned] = 0.1 if lo == 0.0 else -0.1 if hi == 0.0 else 0.0
                data.qpos[address[spanned][0]] = starts[spanned]
                if spanned != motor:
                    model.dof_armature[address[spanned][1]] = 1e6
            mujoco.mj_forward(model, data)
            start = float(data.ten_length[m.index])
            data.ctrl[:] = 0.0
            data.ctrl[m.index] = 1.0
            for _ in range(24):
                mujoco.mj_step(model, data)
            assert data.ten_length[m.index] < start - 1e-3, (m.name, motor)
            assert sign * (data.qpos[address[motor][0]] - starts[motor]) > 0.01, (m.name, motor)


@pytest.mark.parametrize("fibres", ["gait2392", "myoleg"])
def test_left_and_right_fibres_mirror_each_other_and_the_trial_is_deterministic(fibres):
    L0 = fibre_optimal_lengths(fibres)
    assert np.array_equal(L0, L0[MUSCLE_MIRROR_INDEX])
    assert np.array_equal(fibre_length_ranges(fibres), fibre_length_ranges(fibres)[MUSCLE_MIRROR_INDEX])
    assert np.array_equal(force_length_supports(fibres), force_length_supports(fibres)[MUSCLE_MIRROR_INDEX])
    runs = []
    for _ in range(2):
        env = muscle_env(muscle_fibres=fibres, start_noise=0.1)
        obs, _ = env.reset(seed=3)
        rng = np.random.default_rng(4)
        for _ in range(20):
            obs, reward, _, _, info = env.step(rng.uniform(0, 1, NUM_MUSCLES).astype(np.float32))
        runs.append((obs, reward, info["energy"]))
        env.close()
    assert np.array_equal(runs[0][0], runs[1][0]) and runs[0][1:] == runs[1][1:]
    assert runs[0][2] > 0.0


@pytest.mark.parametrize("fibres", ["gait2392", "myoleg"])
def test_the_cited_fibres_pass_the_checkers(fibres):
    import warnings

    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = muscle_env(muscle_fibres=fibres)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)
    env.close()


def test_best_json_records_the_fibres_and_replay_refuses_another_set_by_name():
    """A best.json records every muscle's full fibre (lengthrange, range, lmin, lmax, fpmax), so a
    replay on another preset, or on an edit that keeps L0 (lmin alone), is refused naming the muscle
    and the parameter; one recorded before muscle_fibres= is a swept body, and under another
    preset it is refused in one line that says how to replay it."""
    swept = body_record({"actuation": "muscle", "muscle_fibres": "swept"})
    cited = body_record({"actuation": "muscle", "muscle_fibres": "gait2392"})
    myoleg = body_record({"actuation": "muscle", "muscle_fibres": "myoleg"})
    assert len(swept["muscle_fibres"]) == NUM_MUSCLES and len(swept["muscle_fibres"][0]) == 7
    assert body_record({"actuation": "muscle"}) == myoleg
    assert body_mismatch(swept, cited).startswith("muscle_fibres differs at 25 of 46 muscles (first erector_spinae's ")
    assert body_mismatch(swept, myoleg).startswith(
        "muscle_fibres differs at 22 of 46 muscles (first left_iliopsoas's range[0]: 0.75 then, ")
    edited = copy.deepcopy(myoleg)  # an edit of one muscle's lmin: the same L0, another curve
    vasti = MUSCLE_NAMES.index("left_vasti")
    edited["muscle_fibres"][vasti][4] = 0.5
    assert fibre_optimal_lengths("myoleg")[vasti] == pytest.approx(
        (edited["muscle_fibres"][vasti][1] - edited["muscle_fibres"][vasti][0])
        / (edited["muscle_fibres"][vasti][3] - edited["muscle_fibres"][vasti][2]))
    assert body_mismatch(edited, myoleg).startswith("muscle_fibres differs at 1 of 46 muscles (first left_vasti's lmin: 0.5 then, ")
    older = {k: v for k, v in swept.items() if k != "muscle_fibres"}  # a best.json from before the keyword:
    assert body_mismatch(older, swept) is None  # its body was the swept one, whatever the default is now
    assert body_mismatch(older, myoleg) == ("muscle_fibres: it was made with the swept fibres (recorded before "
                                            "muscle_fibres= existed); replay it with --env-kw muscle_fibres=swept")
    lengths = dict(myoleg, muscle_fibres=[round(float(x), 9) for x in fibre_optimal_lengths("myoleg")])
    assert body_mismatch(lengths, myoleg) is None  # a record of each L0 alone is held to the L0s
    assert body_mismatch(lengths, swept).startswith("muscle_fibres: the optimal fibre lengths differ at 22 of 46")
    assert "muscle_fibres" not in body_record({})


@pytest.mark.parametrize("kwargs, message", [
    ({"actuation": "muscle", "muscle_fibres": "gait2393"},
     "muscle_fibres must be None or one of 'swept', 'gait2392', 'myoleg'; got 'gait2393'"),
    ({"actuation": "muscle", "muscle_fibres": 0.1},
     "muscle_fibres must be None or one of 'swept', 'gait2392', 'myoleg'; got 0.1"),
    ({"muscle_fibres": "gait2392"}, "muscle_fibres needs actuation='muscle'"),
])
def test_refusals_name_the_accepted_values(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gym.make(ENV_ID, engine="mujoco", **kwargs)
    if kwargs.get("actuation") == "muscle":  # a best.json's body is checked by the same line
        with pytest.raises(ValueError, match=message):
            body_record(kwargs)


def test_swept_and_myolegs_fibres_turn_the_hip_and_knee_over_most_of_their_range_gait2392s_do_not():
    """What muscle_fibres's docstring says of each preset: with a joint direction's muscles fully
    excited the swept and MyoLeg bodies flex hip, knee and waist to within 15 % of their limits,
    and MyoLeg's the hip with the knee held at 90 degrees too (a crawl's posture); gait2392's
    fibres' passive forces stop them short of half their range."""
    swept, myoleg, cited = reach("swept"), reach("myoleg"), reach("gait2392")
    for motor in ("left_hip_flexion", "left_knee_flexion", "waist_flexion"):
        angle, limit = swept[motor, 1]
        assert angle > 0.85 * limit and myoleg[motor, 1][0] > 0.85 * limit, motor
        assert cited[motor, 1][0] < 0.5 * limit, motor
    crawl = reach("myoleg", pose={"left_knee_flexion": math.pi / 2})["left_hip_flexion", 1]
    assert crawl[0] > 0.85 * crawl[1]


def test_four_bodies_muscles_reach_what_its_readme_quotes():
    """experiments/four-bodies's muscles (joint_strength=human, muscle_forces=joint_strength,
    myoleg), measured with muscle_reach's --joint-strength and --forces: hip flexion 105 of 120
    degrees, knee flexion 133 of 150; 108 and 138 in a crawl's posture."""
    from humanoid_crawl_env.muscle_reach import crawl_reach, main

    campaign = reach("myoleg", "joint_strength", "human")
    assert round(math.degrees(campaign["left_hip_flexion", 1][0])) == 105
    assert round(math.degrees(campaign["left_knee_flexion", 1][0])) == 133
    assert [round(math.degrees(a)) for a in crawl_reach("myoleg", "joint_strength", "human")] == [108, 138]
    with pytest.raises(SystemExit):  # a force preset the env does not have is refused by the parser
        main(["--forces", "gait2393"])


def test_the_manuals_fibre_table_is_the_codes():
    """docs/mujoco.md tabulates every cited muscle's fibre share, both presets' L0 and its fibre's
    range over its joints' ranges: the numbers a reader takes from it are the code's."""
    from pathlib import Path

    from humanoid_crawl_env.muscle_fibres import fibre_shares

    text = (Path(__file__).resolve().parents[1] / "docs" / "mujoco.md").read_text()
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 7 and cells[0].startswith("`") and cells[2].startswith("0.") and " / " in cells[1]:
            rows[cells[0].strip("`")] = cells
    rho, cited, swept = fibre_shares(), fibre_optimal_lengths("gait2392"), optimal_lengths()
    ranges = fibre_length_ranges("gait2392")
    expected = {}
    for m in MUSCLES:
        if np.isnan(rho[m.index]) or m.motor.startswith("right_"):
            continue
        expected[m.name.removeprefix("left_") if m.motor.startswith("left_") else m.name] = m.index
    assert rows.keys() == expected.keys()
    for name, i in expected.items():
        cells = rows[name]
        assert cells[2] == f"{rho[i]:.3f}" and cells[4] == f"{cited[i] * 100:.1f}", name
        assert cells[3] == f"{standing_lengths()[i] * 100:.1f}" and cells[5] == f"{swept[i] * 100:.1f}", name
        out = not (ranges[i, 0] >= FORCE_LENGTH_SUPPORT[0] and ranges[i, 1] <= FORCE_LENGTH_SUPPORT[1])
        assert cells[6] == f"{ranges[i, 0]:.2f} to {ranges[i, 1]:.2f}" + (" **out**" if out else ""), name


def test_myolegs_operating_ranges_and_curves_are_in_the_mjcf_over_our_swept_ranges():
    """Under muscle_fibres="myoleg" each leg muscle's MuJoCo range, lmin, lmax and fpmax are its
    MyoLeg counterparts' force-weighted means, computed here from the table, over the tendon's
    swept length range (so its fibre sweeps MyoLeg's normalised lengths over our joints' ranges,
    inside its fitted curve's support); the others keep the swept fibres and MuJoCo's curves."""
    env = muscle_env(muscle_fibres="myoleg").unwrapped
    model = env._model
    sources = fibre_sources("myoleg")
    mapped = 0
    for m in MUSCLES:
        gain, bias = model.actuator_gainprm[m.index], model.actuator_biasprm[m.index]
        assert np.array_equal(model.actuator_lengthrange[m.index], length_ranges()[m.index]), m.name
        if sources[m.index].startswith("MyoLeg "):
            mapped += 1
            names = sources[m.index].removeprefix("MyoLeg ").split(":")[0].split(" + ")
            rows = np.array([MYOLEG_MUSCLES[n] for n in names])
            mean = rows[:, 2] @ rows[:, [0, 1, 3, 4, 5]] / rows[:, 2].sum()
            for prm in (gain, bias):
                assert np.allclose(prm[[0, 1, 4, 5, 7]], mean, rtol=1e-12), m.name
            lo, hi = fibre_length_ranges("myoleg")[m.index]
            assert (lo, hi) == pytest.approx(tuple(mean[:2]), rel=1e-9), m.name
            assert mean[2] <= lo and hi <= mean[3], m.name  # inside its active curve's support
        else:
            assert tuple(gain[[0, 1, 4, 5, 7]]) == (0.75, 1.05, 0.5, 1.6, 1.3), m.name
    assert mapped == 22  # the 11 leg muscles a side
    assert np.allclose(_mujoco_L0(model), fibre_optimal_lengths("myoleg"), rtol=1e-12)
    env.close()


def test_the_manuals_myoleg_table_is_the_codes():
    """docs/mujoco.md's MyoLeg table (the left leg): each muscle's range, curves and L0 as the code has them."""
    from pathlib import Path

    from humanoid_crawl_env.muscle_fibres import mujoco_fibres

    text = (Path(__file__).resolve().parents[1] / "docs" / "mujoco.md").read_text()
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 7 and cells[0].startswith("`") and cells[1].startswith("`") and " / " not in cells[1]:
            rows[cells[0].strip("`")] = cells
    _, fibres, curves = mujoco_fibres("myoleg")
    L0 = fibre_optimal_lengths("myoleg")
    expected = {m.name.removeprefix("left_"): m.index for m in MUSCLES
                if m.motor.startswith("left_") and fibre_sources("myoleg")[m.index].startswith("MyoLeg ")}
    assert rows.keys() == expected.keys()
    for name, i in expected.items():
        cells = rows[name]
        assert cells[3] == f"{fibres[i, 0]:.2f} to {fibres[i, 1]:.2f}", name
        assert cells[4] == f"{curves[i, 0]:.2f}, {curves[i, 1]:.2f}" and cells[5] == f"{curves[i, 2]:.2f}", name
        assert cells[6] == f"{L0[i] * 100:.1f}", name


@pytest.mark.parametrize("which, row, message", [
    ("fibre_ranges", (-0.1, 1.05), r"fibre_ranges\[0\] \(rectus_abdominis\) must be a range \(L0\) with 0 <= "
                                   r"range\[0\] < range\[1\]; got \(-0.1, 1.05\)"),
    ("fibre_ranges", (1.05, 0.75), r"fibre_ranges\[0\] \(rectus_abdominis\) must be a range"),
    ("lengthranges", (0.3, 0.2), r"lengthranges\[0\] \(rectus_abdominis\) must be a length range \(m\) with "
                                 r"lengthrange\[0\] < lengthrange\[1\]; got \(0.3, 0.2\)"),
])
def test_muscle_mjcf_refuses_fibre_ranges_mujoco_would_change_silently(which, row, message):
    """MuJoCo 4.0.1 compiles a negative range[0] as its default 0.75 without a word: muscle_mjcf
    refuses it, an empty range and an empty length range, naming the muscle."""
    from humanoid_crawl_env.muscle_fibres import mujoco_fibres
    from humanoid_crawl_env.muscles import muscle_mjcf

    lengthrange, fibres, curves = (a.copy() for a in mujoco_fibres("swept"))
    (fibres if which == "fibre_ranges" else lengthrange)[0] = row
    assert MUSCLE_NAMES[0] == "rectus_abdominis"
    with pytest.raises(ValueError, match=message):
        muscle_mjcf(np.full(NUM_MUSCLES, 100.0), lengthrange, fibres, curves)
