"""The steering controller (issue 48, item 3): a gait library chosen from each cycle by the
body's measured heading and position, switched on cycle boundaries, plain data."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

from humanoid_crawl_env import ENV_ID, NAVIGATE_ENV_ID
from humanoid_crawl_env.directed import wrap_angle
from optimizers.common import Problem, load_controller, rollout, save_controller
from optimizers.library import SteeringController
from optimizers.oscillator_ga.config import GAConfig
from optimizers.oscillator_ga.optimizer import OscillatorGA

COMMANDS = ("forwards", "backwards", "turn_left", "turn_right")


def _gaits(yaw_per_cycle=0.2):
    """Four random integral-frequency gaits of the GA (real oscillator graphs), with measured
    cycles given as data: the turns turning ``yaw_per_cycle`` rad either way."""
    ga = OscillatorGA(GAConfig(population_size=4, survivors=2, offspring_per_survivor=1, integral_frequencies=True),
                      Problem(), seed=3)
    yaw = {"forwards": 0.0, "backwards": 0.0, "turn_left": yaw_per_cycle, "turn_right": -yaw_per_cycle}
    speed = {"forwards": 0.3, "backwards": -0.2, "turn_left": 0.05, "turn_right": 0.05}
    return [{"command": c, "kind": "oscillator_graph", "controller": g.to_dict(),
             "cycles": [{"forward": speed[c], "left": 0.0, "yaw": yaw[c], "energy": 200.0}]}
            for c, g in zip(COMMANDS, ga.ask())]


def test_the_rule_goes_forwards_in_the_dead_band_turns_towards_the_target_and_backs_up_behind():
    steer = SteeringController(_gaits())
    band = math.radians(20)
    assert steer.deadband == pytest.approx(band)
    assert steer.choose_for_bearing(0.0) == steer.choose_for_bearing(band * 0.9) == "forwards"
    assert steer.choose_for_bearing(band * 1.1) == "turn_left"
    assert steer.choose_for_bearing(-band * 1.1) == "turn_right"
    assert steer.choose_for_bearing(math.pi - band * 0.5) == "backwards"
    without_backwards = SteeringController(_gaits()[:1] + _gaits()[2:])
    assert without_backwards.choose_for_bearing(math.pi - band * 0.5) == "turn_left"


def test_the_dead_band_widens_to_half_a_turn_cycle_so_a_turn_cannot_overshoot():
    steer = SteeringController(_gaits(yaw_per_cycle=1.2))
    assert steer.deadband == pytest.approx(0.6)
    assert steer.choose_for_bearing(0.5) == "forwards"


def test_the_lookahead_rule_steers_by_what_the_gaits_were_measured_to_do():
    steer = SteeringController(_gaits(), rule="lookahead")
    assert steer.choose_for_target((2.0, 0.0)) == "forwards"
    assert steer.choose_for_target((-2.0, 0.0)) == "backwards"
    assert steer.choose_for_target((0.0, 2.0)) == "turn_left" and steer.choose_for_target((0.3, -2.0)) == "turn_right"
    # a "backwards" gait that was measured to walk forwards, faster than the forwards gait, and to drift left
    mislabelled = _gaits()
    mislabelled[1]["cycles"] = [{"forward": 0.4, "left": 0.1, "yaw": 0.0, "energy": 200.0}]
    assert SteeringController(mislabelled, rule="lookahead").choose_for_target((2.0, 0.4)) == "backwards"
    assert SteeringController(mislabelled).choose_for_bearing(math.atan2(0.4, 2.0)) == "forwards"  # by its name
    doc = SteeringController(mislabelled, waypoints=[[2.0, 0.0]], rule="lookahead", horizon_cycles=2).to_dict()
    again = SteeringController.from_dict(json.loads(json.dumps(doc)))
    assert (again.rule, again.horizon_cycles) == ("lookahead", 2) and again.to_dict() == doc
    older = {k: v for k, v in doc.items() if k not in ("rule", "horizon_cycles")}  # a file of before the rule
    assert SteeringController.from_dict(older).rule == "bearing"
    unmeasured = _gaits()
    unmeasured[2]["cycles"] = []
    with pytest.raises(ValueError, match="gait 'turn_left' has none"):
        SteeringController(unmeasured, rule="lookahead")
    unmeasured[2]["cycles"] = [{"forward": float("nan"), "left": 0.0, "yaw": 0.1, "energy": 200.0}]
    with pytest.raises(ValueError, match="gait 'turn_left' has a non-finite"):
        SteeringController(unmeasured, rule="lookahead")


def _drive(env, steer, seconds, seed=0):
    obs, info = env.reset(seed=seed)
    actions, infos = [], []
    for step in range(int(seconds * 60)):
        action = steer.act(obs, step / 60)
        actions.append(np.array(action))
        obs, _, terminated, truncated, info = env.step(action)
        infos.append(info)
        if terminated or truncated:
            break
    return np.array(actions), infos


@pytest.mark.parametrize("blend", [False, True])
def test_gaits_switch_only_on_cycle_boundaries_and_blend_over_one_cycle(blend):
    steer = SteeringController(_gaits(), blend=blend)
    env = gym.make(NAVIGATE_ENV_ID)
    actions, _ = _drive(env, steer, 10.0)
    env.close()
    assert len(steer.switches) > 1  # it steered
    assert all(float(t).is_integer() for t, _ in steer.switches)
    (time, gait), before = steer.switches[1], steer.switches[0][1]
    step = int(time * 60) + 30  # half a cycle after the switch
    new, old = steer._tables[gait][30], steer._tables[before][30]
    expected = 0.5 * old + 0.5 * new if blend else new
    np.testing.assert_allclose(actions[step], expected, rtol=0, atol=1e-12)


def test_the_loop_is_closed_on_the_measured_heading_and_position():
    """The first choice (at 2 s) is the rule's for the target's bearing from where the body is and
    faces then; a target on the other side gives another gait."""
    choices = []
    for waypoint in ([0.0, 3.0], [0.0, -3.0]):
        steer = SteeringController(_gaits(), waypoints=[waypoint])
        env = gym.make(ENV_ID)
        _, infos = _drive(env, steer, 2.1)
        env.close()
        at_two = infos[119]  # the state the 2 s choice read
        dx, dy = np.array(waypoint) - at_two["com"][:2]
        bearing = wrap_angle(math.atan2(dy, dx) - at_two["heading"])
        assert steer.switches[-1][0] <= 2.0
        choice = steer.switches[-1][1]
        if abs(abs(bearing) - steer.deadband) > 0.1 and abs(abs(bearing) - (math.pi - steer.deadband)) > 0.1:
            assert choice == steer.choose_for_bearing(bearing)  # away from the rule's edges: the estimate's drift
        choices.append(choice)
    assert choices[0] != choices[1]


def test_a_command_stream_is_followed_on_the_commanded_heading():
    steer = SteeringController(_gaits(), commands=[[2.0, 0.3, 0.0], [4.0, 0.3, 0.6]])
    env = gym.make(ENV_ID)
    _, infos = _drive(env, steer, 8.5)
    env.close()
    chosen = dict(steer.switches)
    start = infos[119]["heading"]
    for second in (3, 4, 5, 6, 7):
        wanted = start + 0.6 * max(0, second - 4)
        error = wrap_angle(wanted - infos[second * 60 - 1]["heading"])
        gait = [g for t, g in steer.switches if t <= second][-1]
        expected = ("turn_left" if error > 0 else "turn_right") if abs(error) > steer.deadband else "forwards"
        assert gait == expected, (second, error, chosen)
    assert steer.switches[-1] == (8.0, None)  # the stream is over: let go


def test_plain_data_replays_bit_identically_in_a_fresh_process(tmp_path):
    steer = SteeringController(_gaits(), waypoints=[[2.0, 0.0], [2.0, 2.0]], blend=True)
    again = SteeringController.from_dict(json.loads(json.dumps(steer.to_dict())))
    problem = Problem(episode_seconds=6.0)
    here = [rollout(problem.make_env(), c, problem) for c in (steer, again)]
    assert here[0] == here[1]
    save_controller(tmp_path / "steer.json", steer, problem)
    out = subprocess.run([sys.executable, "-c", (
        "import sys; from optimizers.common import load_controller, rollout; "
        "c, p = load_controller(sys.argv[1]); r = rollout(p.make_env(), c, p); print(repr((r.distance, r.energy)))"),
        str(tmp_path / "steer.json")], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == repr((here[0].distance, here[0].energy))
    loaded, _ = load_controller(tmp_path / "steer.json")
    assert loaded.to_dict() == steer.to_dict()


MUSCLE_BODY = {"engine": "mujoco", "actuation": "muscle"}


def test_a_steering_file_for_the_muscle_body_is_refused_by_name_on_save_and_load(tmp_path):
    """The steering controller drives the 20 motors: a file of it made for the muscles is
    refused when it is written and when it is read, not at its first step."""
    from humanoid_crawl_env.body_record import body_record
    from optimizers.common.graphs.controller_files import controller_document

    steer = SteeringController(_gaits(), waypoints=[[2.0, 0.0]])
    assert steer.layout.actuation == "torque" and steer.layout.size == 20
    muscles = Problem(episode_seconds=3.0, env_kwargs=MUSCLE_BODY)
    refused = r"steering controller: its controller drives actuation='torque' \(20 outputs\), but the problem's body " \
              r"has actuation='muscle'"
    with pytest.raises(ValueError, match=refused):
        save_controller(tmp_path / "steer.json", steer, muscles)
    assert not (tmp_path / "steer.json").exists()
    doc = controller_document(steer, Problem(episode_seconds=3.0))  # a file written before the check, edited
    doc["problem"] = muscles.to_dict()
    doc["body"] = body_record(MUSCLE_BODY)
    (tmp_path / "steer.json").write_text(json.dumps(doc))
    with pytest.raises(ValueError, match=r"steer.json: its controller drives actuation='torque' \(20 outputs\)") as caught:
        load_controller(tmp_path / "steer.json")
    assert "\n" not in str(caught.value)


def test_a_target_following_file_on_the_navigation_env_records_its_body_and_replays_without_a_flag(tmp_path):
    steer = SteeringController(_gaits())  # no plan: it follows the env's own target
    problem = Problem(env_id=NAVIGATE_ENV_ID, episode_seconds=3.0)
    save_controller(tmp_path / "steer.json", steer, problem)
    doc = json.loads((tmp_path / "steer.json").read_text())
    assert doc["body"]["actuation"] == "torque" and doc["body"]["joint_strength"] == [50.0] * 20
    expected = rollout(problem.make_env(), steer, problem, seed=0)
    out = subprocess.run([sys.executable, "-m", "optimizers.common.cli", "replay", str(tmp_path / "steer.json"),
                          "--strip", str(tmp_path / "s.png"), "--strip-frames", "2"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert f"distance {expected.distance:.3f} m" in out.stdout
    with pytest.raises(ValueError, match=r"its controller drives actuation='torque' \(20 outputs\), but the problem's "
                                         r"body has actuation='muscle'"):
        save_controller(tmp_path / "muscle.json", steer, Problem(env_id=NAVIGATE_ENV_ID, env_kwargs=MUSCLE_BODY))


def test_the_navigation_env_draws_a_course_per_seed_so_it_takes_several_scenarios():
    drawn = Problem(env_id=NAVIGATE_ENV_ID, scenarios=3)
    assert drawn.varied and drawn.stochastic
    with pytest.raises(ValueError, match=r"scenarios=3 needs a world that differs by reset seed .*or no waypoints"):
        Problem(env_id=NAVIGATE_ENV_ID, scenarios=3, env_kwargs={"waypoints": [[2.0, 0.0]]})
    assert not Problem(env_id=NAVIGATE_ENV_ID, env_kwargs={"waypoints": [[2.0, 0.0]]}).stochastic


def test_a_fixed_course_out_of_reach_in_the_trial_is_refused_naming_the_trial_it_needs():
    """20 m in a 5 s trial: the fastest gait measured (0.6 m/s) walks 3 m; the line says how long a
    trial the course needs. 3 m fits a 5 s trial exactly."""
    with pytest.raises(ValueError, match=r"^env keyword waypoints are out of reach: the course is 20.0 m long, and "
                                         r"at most 3 m can be walked in the 5 s trial .*; lengthen the trial "
                                         r"\(episode_seconds\) to at least 34 s, or shorten the course$"):
        Problem(env_id=NAVIGATE_ENV_ID, episode_seconds=5.0, env_kwargs={"waypoints": [[20.0, 0.0]]})
    Problem(env_id=NAVIGATE_ENV_ID, episode_seconds=5.0, env_kwargs={"waypoints": [[3.0, 0.0]]})


@pytest.mark.parametrize("change, message", [
    (lambda d: d.update(gaits=[]), "needs a library of at least one gait"),
    (lambda d: d["gaits"][0]["controller"]["edges"][0].update(target="tail"), "malformed oscillator_graph"),
    (lambda d: d["gaits"][0].update(kind="sb3_ppo"), "controller kind must be one of oscillator_graph"),
    (lambda d: d.update(waypoints=[[50.0, 0.0]]), "out of reach"),
    (lambda d: d.update(waypoints=[[1.0, 0.0]], commands=[[1.0, 0.0, 0.0]]), "waypoints or commands, not both"),
    (lambda d: d.update(commands=[[0.0, 0.3, 0.0]]), r"commands must be a list of \[seconds > 0"),
    (lambda d: d.update(commands="north"), "commands must be a list"),
    (lambda d: d.update(turbo=True), "unknown steering controller field"),
    (lambda d: d.update(rule="astar"), "rule must be one of bearing, lookahead"),
    (lambda d: d.update(rule="lookahead", horizon_cycles=9), r"horizon_cycles must be an integer in 1..6"),
])
def test_a_bad_steering_controller_is_one_clear_line(change, message):
    doc = SteeringController(_gaits()).to_dict()
    change(doc)
    with pytest.raises(ValueError, match=message) as caught:
        SteeringController.from_dict(doc)
    assert "\n" not in str(caught.value)


def test_without_a_plan_it_needs_the_navigation_envs_target():
    steer = SteeringController(_gaits())
    env = gym.make(ENV_ID)
    with pytest.raises(ValueError, match="follows HumanoidCrawlNavigate-v0's target"):
        _drive(env, steer, 2.1)
    env.close()


def _library():
    from optimizers.library import GaitLibrary
    from optimizers.library.library_file import gait_from_dict

    return GaitLibrary([gait_from_dict(g, "test") for g in _gaits()])


def test_a_library_follows_a_course_scored_as_the_issue_scores_one():
    from optimizers.library.following import follow_course

    results = [follow_course(_library(), seed=5, seconds=8.0) for _ in range(2)]
    assert results[0] == results[1]  # deterministic
    r = results[0]
    assert r.waypoints == 3 and 0 <= r.reached <= 3 and (r.time is None) == (r.reached < 3)
    assert r.path_ratio > 0 and r.energy_per_metre > 0 and not r.diverged
    assert r.gaits[0] == (0.0, "forwards") and len(r.gaits) > 1
    ahead = follow_course(_library(), seed=5, seconds=8.0, rule="lookahead")  # the other rule closes the loop too
    assert ahead.gaits[0] == (0.0, "forwards") and not ahead.diverged
    assert ahead == follow_course(_library(), seed=5, seconds=8.0, rule="lookahead")


def test_library_follow_from_the_command_line(tmp_path):
    from optimizers.library import save_library

    save_library(_library(), tmp_path / "lib.json")
    out = subprocess.run([sys.executable, "-m", "optimizers.common.cli", "library", "follow", str(tmp_path / "lib.json"),
                          "--seed", "3"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "waypoints reached:" in out.stdout and " of 3 (" in out.stdout
    bad = subprocess.run([sys.executable, "-m", "optimizers.common.cli", "library", "follow", str(tmp_path / "no.json")],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "gait library not found" in bad.stderr


def test_following_a_library_on_another_body_is_refused_by_name(tmp_path):
    """As replay refuses a best.json on another body: a library's gaits on the body they were
    evolved on, or one line naming what differs, before any step."""
    from optimizers.library import save_library
    from optimizers.library.following import follow_course

    with pytest.raises(ValueError, match=r"change the body this library's gaits were evolved on: joint_strength "
                                         r"differs at 20 of 20 entries"):
        follow_course(_library(), seed=0, env_kwargs={"joint_strength": 10}, seconds=1.0)
    with pytest.raises(ValueError, match=r"joint_springs was None, now 'human'"):
        follow_course(_library(), seed=0, env_kwargs={"joint_springs": "human"}, seconds=1.0)
    save_library(_library(), tmp_path / "lib.json")
    out = subprocess.run([sys.executable, "-m", "optimizers.common.cli", "library", "follow", str(tmp_path / "lib.json"),
                          "--env-kw", "joint_strength=10"], capture_output=True, text=True)
    assert out.returncode == 2 and out.stdout == ""
    assert len(out.stderr.strip().splitlines()) == 1 and "joint_strength differs" in out.stderr


def test_the_bench_times_the_steering_act_beside_a_physics_step():
    from optimizers.library.bench import steering_cost

    cost = steering_cost(seconds=1.0, repeats=1)
    assert cost["act s"] > 0 and cost["physics step s"] > 0
    assert cost["ratio"] == cost["act s"] / cost["physics step s"]
