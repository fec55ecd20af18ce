"""The varied environments of §4 (start noise, terrain, friction range, pushes) and the injury
tally, on real PyBullet: determinism per seed, bad values, and the scripted falls."""

import math
import re

import numpy as np
import pybullet as p
import pytest

from humanoid_crawl_env import MOTOR_NAMES, HumanoidCrawlEnv
from humanoid_crawl_env.injury import BACK_PRICE, HEAD_FORCE_THRESHOLD, HEAD_PRICE
from humanoid_crawl_env.tally import EpisodeTally, safe_efficiency
from humanoid_crawl_env.terrain import DEFAULT_ROUGH_AMPLITUDE

VARIED = {
    "start_noise": {"start_noise": [0.01, 0.1]},
    "rough": {"terrain": "rough"},
    "friction_range": {"friction_range": [0.5, 1.1]},
    "pushes": {"pushes": 20.0},
}
IDX = {name: i for i, name in enumerate(MOTOR_NAMES)}


def _actions(steps: int = 300) -> np.ndarray:
    return 0.5 * np.sin(2 * np.pi * np.arange(steps)[:, None] / 60 + np.arange(20))


def _play(env: HumanoidCrawlEnv, seed: int, steps: int = 300) -> dict:
    env.reset(seed=seed)
    terminated, measures = env.play(_actions(steps))
    assert not terminated
    return measures


@pytest.mark.parametrize("kwargs", [{"terrain": "slope", "slope_degrees": -5.0},
                                    {"injury": True, "terrain": "rough", "pushes": 20.0}])
def test_a_slope_and_the_injury_tally_are_bit_identical_for_a_seed(kwargs):
    env = HumanoidCrawlEnv(**kwargs)
    try:
        a, b = _play(env, 7), _play(env, 7)
        fresh = HumanoidCrawlEnv(**kwargs)
        c = _play(fresh, 7)
        fresh.close()
    finally:
        env.close()
    keys = ("distance", "energy", "com") + (("injury", "injury_head", "injury_back", "safe_efficiency")
                                            if kwargs.get("injury") else ())
    for key in keys:
        assert key in a and np.array_equal(a[key], b[key]) and np.array_equal(a[key], c[key]), key
    assert a["distance"] != 0.0


@pytest.mark.parametrize("name", sorted(VARIED))
def test_each_variation_is_bit_identical_for_a_seed_and_differs_between_seeds(name):
    env = HumanoidCrawlEnv(**VARIED[name])
    try:
        a, b, other = _play(env, 7), _play(env, 7), _play(env, 8)
        fresh = HumanoidCrawlEnv(**VARIED[name])
        c = _play(fresh, 7)
        fresh.close()
    finally:
        env.close()
    for key in ("distance", "energy", "com"):
        assert np.array_equal(a[key], b[key]) and np.array_equal(a[key], c[key]), key
    assert not np.array_equal(a["com"], other["com"])


def test_every_variation_off_is_the_paper_env_bit_for_bit():
    plain, explicit = HumanoidCrawlEnv(), HumanoidCrawlEnv(start_noise=0.0, terrain="flat", friction_range=None,
                                                           pushes=0.0, injury=False)
    try:
        a, b = _play(plain, 3), _play(explicit, 3)
    finally:
        plain.close()
        explicit.close()
    assert a["distance"] == b["distance"] and np.array_equal(a["com"], b["com"])


def test_start_noise_is_reset_noise_scale_under_its_gymnasium_name():
    new, old = HumanoidCrawlEnv(start_noise=1e-2), HumanoidCrawlEnv(reset_noise_scale=1e-2)
    try:
        obs_new, _ = new.reset(seed=5)
        obs_old, _ = old.reset(seed=5)
    finally:
        new.close()
        old.close()
    assert np.array_equal(obs_new, obs_old)
    assert 0 < np.abs(obs_new[:20]).max() <= 1e-2
    assert np.all(obs_new[20:40] == 0)  # velocities untouched without the second number


def test_start_noise_with_velocities():
    env = HumanoidCrawlEnv(start_noise=[0.0, 0.5])
    try:
        obs, _ = env.reset(seed=1)
    finally:
        env.close()
    assert np.all(obs[:20] == 0)
    assert 0.05 < np.abs(obs[20:40]).max() <= 0.5


@pytest.mark.parametrize("kwargs, message", [
    ({"start_noise": -0.1}, "start_noise must be"),
    ({"start_noise": [0.1, 0.2, 0.3]}, "start_noise must be"),
    ({"start_noise": "big"}, "start_noise must be"),
    ({"start_noise": 4.0}, "start_noise must be a number in [0, pi]"),
    ({"start_noise": [0.1, 101.0]}, "rad/s in [0, 100]"),
    ({"reset_noise_scale": 3.5}, "reset_noise_scale must be in [0, pi]"),
    ({"start_noise": 0.1, "reset_noise_scale": 0.1}, "not both"),
    ({"reset_noise_scale": "x"}, "reset_noise_scale must be a number; got 'x'"),
    ({"friction": "x"}, "friction must be a number; got 'x'"),
    ({"terrain": "hilly"}, "terrain must be one of 'flat', 'rough', 'slope'"),
    ({"terrain": "rough", "rough_amplitude": 0.0}, "rough_amplitude must be a number in (0, 0.3]"),
    ({"rough_amplitude": 2.0}, "rough_amplitude must be"),
    ({"rough_wavelength": 0.01}, "rough_wavelength must be a number in [0.2, 10]"),
    ({"slope_degrees": 45}, "slope_degrees must be a number in [-30, 30]"),
    ({"friction_range": [1.1, 0.5]}, "friction_range must be [low, high] with 0 <= low <= high <= 10"),
    ({"friction_range": 0.5}, "friction_range must be"),
    ({"pushes": -1}, "pushes must be a number in [0, 200]"),
    ({"pushes": 1e4}, "pushes must be"),
    ({"push_interval": 0.01}, "push_interval must be a number in [0.5, 1e+06]"),
    ({"injury": "yes"}, "injury must be True or False"),
    ({"injury_weight": -1}, "injury_weight must be"),
    ({"injury_weight": float("inf")}, "injury_weight must be a number in [0, 1e+06]"),
])
def test_bad_variation_keywords_are_clear_errors(kwargs, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        HumanoidCrawlEnv(**kwargs)


def _start_gap(env: HumanoidCrawlEnv) -> float:
    """The smallest gap (m) between the standing body and the ground PyBullet collides with,
    by ray tests straight down through each foot's sole (the lowest links)."""
    body, c = env.humanoid.body, env._client
    gaps = []
    for link in (env.humanoid.link_index("left_foot"), env.humanoid.link_index("right_foot")):
        (x0, y0, z0), (x1, y1, _) = p.getAABB(body, link, physicsClientId=c)
        points = [(x, y) for x in np.linspace(x0, x1, 7) for y in np.linspace(y0, y1, 4)]
        hits = p.rayTestBatch([(x, y, z0 + 0.001) for x, y in points], [(x, y, z0 - 1.0) for x, y in points],
                              physicsClientId=c)
        gaps += [z0 - h[3][2] for h in hits if h[0] in env.humanoid.ground.bodies]
    return min(gaps)


@pytest.mark.parametrize("kwargs", [{"terrain": "slope"}, {"terrain": "slope", "slope_degrees": -20.0},
                                    {"terrain": "rough"}, {"terrain": "rough", "rough_amplitude": 0.3}])
def test_the_body_starts_standing_above_any_ground(kwargs):
    flat = HumanoidCrawlEnv()
    flat.reset(seed=2)
    flat_gap = _start_gap(flat)
    flat.close()
    env = HumanoidCrawlEnv(**kwargs)
    try:
        for seed in range(5):
            env.reset(seed=seed)
            gap = _start_gap(env)
            assert flat_gap - 1e-9 <= gap < flat_gap + 4 * env.rough_amplitude + 0.03
    finally:
        env.close()


def test_rough_ground_is_new_per_seed_and_of_the_stated_amplitude():
    env = HumanoidCrawlEnv(terrain="rough")
    try:
        env.reset(seed=0)
        h0 = env.humanoid.ground.heights.copy()
        env.reset(seed=1)
        h1 = env.humanoid.ground.heights
        # the heightfield PyBullet collides with is the one drawn
        x, y = 1.3, -0.7
        hit = p.rayTest([x, y, 1.0], [x, y, -1.0], physicsClientId=env._client)[0]
        assert hit[3][2] == pytest.approx(env.humanoid.ground.height(x, y), abs=2e-3)
    finally:
        env.close()
    assert not np.array_equal(h0, h1)
    assert h0.min() == pytest.approx(0.0, abs=1e-12)
    assert h0.max() == pytest.approx(2 * DEFAULT_ROUGH_AMPLITUDE, rel=1e-6)


def _bumps_per_metre(wavelength: float) -> float:
    """Local maxima of the ground's height along seven lines parallel to x, 8 m each, per metre."""
    env = HumanoidCrawlEnv(terrain="rough", rough_wavelength=wavelength)
    try:
        env.reset(seed=0)
        ground = env.humanoid.ground
        xs = np.arange(-4.0, 4.0, 0.01)
        count = 0
        for y in np.linspace(-3.0, 3.0, 7):
            h = np.array([ground.height(x, y) for x in xs])
            count += int(((h[1:-1] > h[:-2]) & (h[1:-1] >= h[2:])).sum())
    finally:
        env.close()
    return count / (7 * 8.0)


def test_rough_wavelength_is_the_distance_between_bumps():
    short, default, long = _bumps_per_metre(0.5), _bumps_per_metre(1.0), _bumps_per_metre(2.0)
    assert 0.6 < default < 1.2  # about one bump a wavelength along a line
    assert 3.0 < short / long < 5.5  # four times the wavelength, about a quarter of the bumps


def test_slope_distance_is_measured_in_the_slopes_plane():
    a = math.radians(5.0)
    tally = EpisodeTally(start_time=0.0, axes=np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0]]))
    tally.record(0.0, np.array([0.0, 0.0, 1.0]), 0.0)
    tally.record(1.0, np.array([3 * math.cos(a), 4.0, 1.0 + 3 * math.sin(a)]), 0.0)
    assert tally.distance == pytest.approx(5.0)
    env = HumanoidCrawlEnv(terrain="slope", slope_degrees=10.0)
    try:
        env.reset(seed=0)
        np.testing.assert_allclose(env._tally.axes[0], [math.cos(math.radians(10)), 0, math.sin(math.radians(10))])
        # the plane PyBullet collides with rises along +x as stated
        hit = p.rayTest([2.0, 0.0, 2.0], [2.0, 0.0, -2.0], physicsClientId=env._client)[0]
        assert hit[3][2] == pytest.approx(2.0 * math.tan(math.radians(10.0)), abs=1e-6)
    finally:
        env.close()


def test_friction_range_draws_the_ground_friction_per_episode():
    env = HumanoidCrawlEnv(friction_range=[0.5, 1.1])
    try:
        drawn = []
        for seed in range(5):
            env.reset(seed=seed)
            drawn.append(env.scenario["friction"])
            assert p.getDynamicsInfo(env.humanoid.plane, -1, physicsClientId=env._client)[1] == pytest.approx(drawn[-1])
    finally:
        env.close()
    assert all(0.5 <= f <= 1.1 for f in drawn) and len(set(drawn)) == 5


def test_a_push_changes_the_bodys_momentum_by_its_impulse():
    """On frictionless ground only the push changes the horizontal momentum: the centre of
    mass's horizontal velocity jumps by impulse / mass in the push's direction."""
    env = HumanoidCrawlEnv(pushes=30.0, friction=0.0, self_collision=False)
    try:
        env.reset(seed=4)
        total_mass = env.humanoid.total_mass
        push_step = int(env._pushes.next_substep // env.frame_skip)  # the control step holding the push
        coms = []
        for k in range(push_step + 3):
            env.step(np.zeros(20))
            coms.append(env._com.copy())
        push = env.scenario["pushes"][0]
    finally:
        env.close()
    v_before = (coms[push_step - 1] - coms[push_step - 2])[:2] / env.dt
    v_after = (coms[push_step + 2] - coms[push_step + 1])[:2] / env.dt
    expected = 30.0 / total_mass * np.array([math.cos(push["direction"]), math.sin(push["direction"])])
    np.testing.assert_allclose(v_after - v_before, expected, atol=0.03 * np.linalg.norm(expected))


def test_pushes_come_after_the_start_time_at_the_stated_intervals():
    env = HumanoidCrawlEnv(pushes=20.0, push_interval=2.0)
    try:
        env.reset(seed=0)
        env.play(np.zeros((1200, 20)))
        times = [push["time"] for push in env.scenario["pushes"]]
    finally:
        env.close()
    assert times[0] > env.start_time + 1.0 - 1e-9
    gaps = np.diff(times)
    assert len(times) >= 6 and np.all(gaps >= 1.0 - 1e-9) and np.all(gaps <= 3.0 + 1 / 240)


# -- injury -------------------------------------------------------------------------------------

def _pd(targets: dict[str, float], ramp: float, kp: float, kd: float = 0.3):
    """A scripted motion: PD torques towards joint angles (degrees) reached over ``ramp`` s."""
    goal = np.zeros(20)
    for name, degrees in targets.items():
        goal[IDX[name]] = math.radians(degrees)

    def act(obs: np.ndarray, t: float) -> np.ndarray:
        s = min(1.0, t / ramp) if ramp else 1.0
        return np.clip(kp * (goal * s - obs[:20]) - kd * obs[20:40], -1, 1)
    return act


def _both(name: str, degrees: float) -> dict[str, float]:
    return {f"left_{name}": degrees, f"right_{name}": degrees}


HEAD_FIRST = _pd({**_both("hip_flexion", 90), "waist_flexion": 60, "neck_flexion": -50,
                  **_both("shoulder_flexion", -50)}, 0.0, 4.0)
"""Dive: fold at the hips and waist at once, arms back, chin up: the head leads the fall."""
SIT_DOWN = _pd({**_both("knee_flexion", 130), **_both("hip_flexion", 100), **_both("ankle_dorsiflexion", 20),
                "waist_flexion": 30, "neck_flexion": 20, **_both("shoulder_flexion", 60)}, 1.5, 2.0)
"""Sit down: bend knees and hips together over 1.5 s, trunk and arms forward, chin in."""


def _script(act, seconds: float = 8.0, **kwargs) -> dict:
    env = HumanoidCrawlEnv(injury=True, **kwargs)
    try:
        obs, info = env.reset(seed=0)
        for k in range(int(seconds * 60)):
            obs, _, _, _, info = env.step(act(obs, k / 60))
    finally:
        env.close()
    return info


def test_head_injury_tells_a_head_first_fall_from_a_controlled_sit_down():
    dive, sit, limp = _script(HEAD_FIRST), _script(SIT_DOWN), _script(lambda obs, t: np.zeros(20))
    assert dive["injury_head"] > 50.0  # N·s above 1000 N: several blows
    assert limp["injury_head"] > 10.0  # a limp fall strikes the head once, at about 4 m/s
    assert sit["injury_head"] == 0.0  # the head never met the ground with more than HEAD_FORCE_THRESHOLD
    for info in (dive, sit, limp):
        assert info["injury"] == pytest.approx(HEAD_PRICE * info["injury_head"] + BACK_PRICE * info["injury_back"])


def test_back_injury_counts_sliding_on_the_trunk_and_not_lying_still():
    still = _script(lambda obs, t: np.zeros(20), seconds=4.0)
    still_longer = _script(lambda obs, t: np.zeros(20), seconds=10.0)
    shoved = _script(lambda obs, t: np.zeros(20), seconds=10.0, pushes=100.0, push_interval=1.0)
    assert still_longer["injury_back"] - still["injury_back"] < 1.0  # J: lying still does no friction work
    assert shoved["injury_back"] - still["injury_back"] > 50.0  # shoved along the ground on its trunk


def _then_limp(act, seconds: float):
    """``act`` until ``seconds``, then every motor off: the fall itself, without the held pose after it."""
    return lambda obs, t: act(obs, t) if t < seconds else np.zeros(20)


def test_back_injury_on_the_scripted_falls_is_the_slide_of_the_landing_and_stops_at_rest():
    sit, dive = _then_limp(SIT_DOWN, 1.8), _then_limp(HEAD_FIRST, 1.5)
    sat, sat_later, dived, dived_later = _script(sit, 4.0), _script(sit, 8.0), _script(dive, 4.0), _script(dive, 8.0)
    assert 5.0 < sat["injury_back"] < 100.0  # J: the seat slides a few cm as it lands
    assert dived["injury_back"] < 5.0  # the dive lands on the chest and head, which do not slide
    assert dived["injury_head"] > 50.0 and sat["injury_head"] == 0.0  # the head term tells them apart
    assert sat_later["injury_back"] - sat["injury_back"] < 0.5  # at rest, no more work
    assert dived_later["injury_back"] - dived["injury_back"] < 0.5
    # (Held by the script's PD torques instead, the pose chatters at 60 Hz and grinds the seat
    # on the ground, which the term counts as the friction work it is: see the README.)


def test_resting_on_the_head_is_below_the_threshold():
    """Lying prone after a limp fall, the head carries its weight and the chest's lean: far below
    HEAD_FORCE_THRESHOLD, so no injury accrues while resting."""
    env = HumanoidCrawlEnv(injury=True)
    try:
        env.reset(seed=0)
        env.play(np.zeros((240, 20)))  # fallen and settled by 4 s
        before = env._injury.head
        head = env.humanoid.link_index("head")
        forces = []
        for _ in range(120):
            env.step(np.zeros(20))
            forces.append(sum(cp[9] for cp in p.getContactPoints(bodyA=env.humanoid.body, physicsClientId=env._client)
                              if cp[2] != env.humanoid.body and cp[3] == head))
        after = env._injury.head
    finally:
        env.close()
    assert 0 < max(forces) < HEAD_FORCE_THRESHOLD / 2
    assert after == before


def test_safe_efficiency_is_efficiency_with_injury_charged():
    info = _script(HEAD_FIRST, seconds=4.0, injury_weight=0.5)
    assert info["safe_efficiency"] == pytest.approx(
        safe_efficiency(info["distance"], info["energy"], info["injury"], 1000.0, 0.5))
    assert info["safe_efficiency"] < info["efficiency"]


def test_injury_keys_only_with_the_tally_and_play_matches_step():
    env = HumanoidCrawlEnv(injury=True)
    try:
        acts = _actions(240)
        env.reset(seed=0)
        for a in acts:
            *_, info = env.step(a)
        env.reset(seed=0)
        _, measures = env.play(acts)
    finally:
        env.close()
    for key in ("injury", "injury_head", "injury_back", "safe_efficiency"):
        assert measures[key] == info[key]
    plain = HumanoidCrawlEnv()
    try:
        _, info = plain.reset(seed=0)
    finally:
        plain.close()
    assert "injury" not in info


def test_rendering_rough_ground_changes_no_physics():
    drawn, plain = HumanoidCrawlEnv(terrain="rough", render_mode="rgb_array"), HumanoidCrawlEnv(terrain="rough")
    try:
        a, b = _play(drawn, 3, 120), _play(plain, 3, 120)
        frame = drawn.render()
    finally:
        drawn.close()
        plain.close()
    assert np.array_equal(a["com"], b["com"]) and frame.shape == (240, 320, 3)
