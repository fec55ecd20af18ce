"""Controllers for any body: the GA's graphs (open and closed loop), CMA-ES's bank and PPO take
their output size from the problem's body, best.json records that body, and a mismatch is refused."""

import json

import numpy as np
import pytest

from humanoid_crawl_env.action_layout import LAYOUTS
from humanoid_crawl_env.muscles import MUSCLE_ANTAGONIST_INDEX, MUSCLE_MIRROR_INDEX, MUSCLES, NUM_MUSCLES
from optimizers.cma_es import CMAConfig, CMAES
from optimizers.common import Budget, Constraints, Problem, load_controller, rollout
from optimizers.common.running import runner as harness
from optimizers.common.gaits.replay import on_another_world
from optimizers.oscillator_ga import GAConfig, OscillatorGA
from optimizers.ppo import PPOTrainer

MUSCLE = Problem(episode_seconds=1.0, env_kwargs={"engine": "mujoco", "actuation": "muscle", "start_time": 0.5})
SMALL = dict(population_size=4, survivors=1, offspring_per_survivor=3)


@pytest.fixture(scope="module")
def env():
    e = MUSCLE.make_env()
    yield e
    e.close()


def test_the_gas_open_and_closed_loop_graphs_drive_every_muscle(env):
    for config in (GAConfig(**SMALL), GAConfig(**SMALL, sensors=True)):
        ga = OscillatorGA(config, MUSCLE, seed=0)
        controllers = ga.ask()
        fitness = [rollout(env, c, MUSCLE).fitness for c in controllers]
        assert all(np.isfinite(fitness))
        ga.tell(controllers, fitness)
        child = ga.ask()[-1]  # a mutant keeps its parent's body
        assert child.graph.layout.actuation == "muscle"
        obs, _ = env.reset(seed=0)
        action = child.actions(np.arange(3) / 60.0)[0] if not config.sensors else child.act(obs, 0.0)
        assert np.shape(action) == (NUM_MUSCLES,)
        assert child.to_dict()["actuation"] == "muscle"
        again = type(child).from_dict(json.loads(json.dumps(child.to_dict())))
        assert np.array_equal(again.graph.targets, child.graph.targets)


@pytest.mark.parametrize("symmetry", ["symmetric", "antisymmetric"])
def test_the_ga_under_symmetry_drives_only_the_free_muscles_and_the_right_side_follows(env, symmetry):
    contacts = Problem(episode_seconds=1.0, env_kwargs={**MUSCLE.env_kwargs, "contact_sensors": True})
    ga = OscillatorGA(GAConfig(**SMALL, symmetry=symmetry, sensors=True), contacts, seed=1)
    layout = LAYOUTS["muscle"]
    for controller in ga.ask():
        assert not set(controller.graph.targets.tolist()) & set(layout.right.tolist())
    closed = contacts.make_env()
    obs, _ = closed.reset(seed=0)
    excitation = ga.ask()[0].act(obs, 0.3)
    assert np.shape(excitation) == (NUM_MUSCLES,)
    closed.close()


def test_symmetry_on_muscles_ties_each_right_muscle_to_its_mirror_or_its_mirrors_antagonist():
    layout = LAYOUTS["muscle"]
    outputs = np.random.default_rng(0).uniform(0, 1, (5, NUM_MUSCLES))
    symmetric = Constraints(symmetry="symmetric").apply_symmetry(outputs.copy(), layout)
    antisymmetric = Constraints(symmetry="antisymmetric").apply_symmetry(outputs.copy(), layout)
    for m in MUSCLES:
        if not m.motor.startswith("right_"):
            assert np.array_equal(symmetric[:, m.index], outputs[:, m.index])  # left and mid-line stay free
            continue
        left = MUSCLES[MUSCLE_MIRROR_INDEX[m.index]]
        assert np.array_equal(symmetric[:, m.index], outputs[:, left.index])
        assert np.array_equal(antisymmetric[:, m.index], outputs[:, MUSCLE_ANTAGONIST_INDEX[left.index]])


def test_cma_es_bank_has_one_row_per_muscle(env):
    cma = CMAES(CMAConfig(population_size=4, harmonics=1), MUSCLE, seed=0)
    assert cma.dimension == NUM_MUSCLES * 3
    controllers = cma.ask()
    assert controllers[0].actions(np.arange(4) / 60.0).shape == (4, NUM_MUSCLES)
    cma.tell(controllers, [rollout(env, c, MUSCLE).fitness for c in controllers])


def test_ppo_trains_on_the_muscle_body_and_its_best_json_records_the_body(tmp_path):
    run = harness.run("ppo", MUSCLE, Budget(12.0), seed=0, run_dir=tmp_path / "ppo",
                      options={**PPOTrainer.SMOKE_OPTIONS, "n_evaluations": 2})
    doc = json.loads((run.run_dir / "best.json").read_text())
    assert doc["body"]["actuation"] == "muscle" and len(doc["body"]["muscle_forces"]) == NUM_MUSCLES
    controller, _ = load_controller(run.run_dir / "best.json")
    obs, _ = MUSCLE.make_env().reset(seed=0)
    assert np.shape(controller.act(obs, 0.0)) == (NUM_MUSCLES,)


@pytest.fixture(scope="module")
def ga_best(tmp_path_factory):
    """A GA run on the human-strength torque body: its best.json."""
    problem = Problem(episode_seconds=3.0, env_kwargs={"start_time": 1.0, "joint_strength": "human"})
    run = harness.run("ga", problem, Budget(3.0 * 8), seed=0, run_dir=tmp_path_factory.mktemp("ga") / "run",
                      options=SMALL)
    return run.run_dir / "best.json"


def test_best_json_records_the_body_and_an_edited_body_is_refused_by_name(ga_best, tmp_path):
    doc = json.loads(ga_best.read_text())
    assert doc["body"]["actuation"] == "torque" and doc["body"]["joint_springs"] is None
    assert doc["body"]["joint_strength"][14] == pytest.approx(150.2, abs=0.1)  # the human knee, N·m
    load_controller(ga_best)
    doc["body"]["joint_strength"][14] = 50.0
    edited = tmp_path / "best.json"
    edited.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match=r"made for another body .* joint_strength differs at 1 of 20 entries "
                                         r"\(first left_knee_flexion: 50.0 then"):
        load_controller(edited)


def test_a_best_of_the_old_40_monoarticular_muscles_is_refused_by_name():
    from humanoid_crawl_env.body_record import body_mismatch, body_record

    now = body_record(MUSCLE.env_kwargs)
    assert now["muscles"] == "46 muscles, 6 biarticular" and len(now["muscle_forces"]) == NUM_MUSCLES
    old = {k: v for k, v in now.items() if k != "muscles"} | {"muscle_forces": now["muscle_forces"][:40]}
    assert body_mismatch(old, now) == ("muscles: it was made for the 40 monoarticular muscles (recorded before "
                                       "the biarticular ones), now '46 muscles, 6 biarticular'")
    other = body_record({**MUSCLE.env_kwargs, "muscle_forces": "joint_strength"})
    assert body_mismatch(now, other).startswith("muscle_forces differs at ")
    assert body_mismatch(now, body_record(MUSCLE.env_kwargs)) is None


def test_a_torque_graph_on_a_muscle_problem_is_refused(ga_best, tmp_path):
    doc = json.loads(ga_best.read_text())
    doc.pop("body")
    doc["problem"]["env_kwargs"] |= {"engine": "mujoco", "actuation": "muscle"}
    edited = tmp_path / "best.json"
    edited.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match=r"its controller drives actuation='torque' \(20 outputs\), but the "
                                         r"problem's body has actuation='muscle'"):
        load_controller(edited)


def test_replay_on_another_body_is_refused_by_name(ga_best):
    controller, problem = load_controller(ga_best)
    with pytest.raises(ValueError, match=r"change the body this controller was made for: joint_strength differs"):
        on_another_world(controller, problem, {"joint_strength": 50.0})
    with pytest.raises(ValueError, match=r"joint_springs was None, now 'human'"):
        on_another_world(controller, problem, {"joint_springs": "human"})
    assert on_another_world(controller, problem, {"friction": 0.5}).env_kwargs["friction"] == 0.5


def test_a_muscle_graph_draws_with_its_muscles(tmp_path):
    from optimizers.common.graphs.drawing import draw_graph

    controller = OscillatorGA(GAConfig(**SMALL), MUSCLE, seed=0).ask()[0]
    assert draw_graph(controller, tmp_path / "graph.png").stat().st_size > 1000
