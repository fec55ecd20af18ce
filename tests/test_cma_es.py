"""CMA-ES on the oscillator bank: the controller (periodic, vectorised, JSON), and the optimiser
(one seed one result, independent of NumPy's global generator, pickle = checkpoint), with real
PyBullet trials and real pycma."""

from __future__ import annotations

import json
import math
import pickle

import numpy as np
import pytest

from optimizers import harness
from optimizers.api import Budget, Problem, load_controller, rollout, save_controller
from optimizers.cma_es import CMAES, CMAConfig, OscillatorBankController
from optimizers.evaluation import SerialEvaluator

PROBLEM = Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5})
SMALL = CMAConfig(**CMAES.SMOKE_OPTIONS)  # 6 per generation, 80 weights


@pytest.fixture(scope="module")
def evaluator():
    ev = SerialEvaluator(PROBLEM)
    yield ev
    ev.close()


def run_generations(optimizer: CMAES, evaluator: SerialEvaluator, generations: int) -> list[list[float]]:
    """The harness's loop, without its files: ask, evaluate by real trials, tell."""
    history = []
    for _ in range(generations):
        controllers = optimizer.ask()
        fitness = [r.fitness for r in evaluator.evaluate(controllers)]
        optimizer.tell(controllers, fitness)
        history.append(fitness)
    return history


def random_bank(seed: int, harmonics: int = 3) -> OscillatorBankController:
    rng = np.random.default_rng(seed)
    return OscillatorBankController(rng.uniform(-0.3, 0.3, 20), rng.uniform(-1, 1, (20, harmonics)),
                                    rng.uniform(-1, 1, (20, harmonics)))


# -- the controller -------------------------------------------------------------------------------

def test_bank_actions_are_periodic_with_period_one_second():
    bank = random_bank(0)
    t = np.linspace(0.0, 1.0, 61)
    a = bank.actions(t)
    for shift in (1.0, 2.0, 17.0):
        np.testing.assert_allclose(bank.actions(t + shift), a, rtol=0, atol=1e-9)
    assert not np.allclose(bank.actions(t + 0.5), a)  # not periodic with a shorter period
    assert a.shape == (61, 20)


def test_bank_is_the_sum_of_integral_frequency_oscillators():
    """w sin(2 pi k t + phase) on one motor == sine weight w cos(phase), cosine weight w sin(phase)."""
    w, k, phase, motor = 0.7, 2, 0.9, 5
    sine, cosine = np.zeros((20, 3)), np.zeros((20, 3))
    sine[motor, k - 1], cosine[motor, k - 1] = w * math.cos(phase), w * math.sin(phase)
    bank = OscillatorBankController(np.zeros(20), sine, cosine)
    t = np.arange(120) / 60
    expected = np.zeros((120, 20))
    expected[:, motor] = w * np.sin(2 * np.pi * k * t + phase)
    np.testing.assert_allclose(bank.actions(t), expected, atol=1e-12)


def test_bank_act_matches_vectorised_actions():
    bank = random_bank(1)
    t = np.arange(90) / 60
    np.testing.assert_allclose(np.array([bank.act(np.zeros(53), float(s)) for s in t]), bank.actions(t),
                               rtol=0, atol=1e-12)


def test_bank_json_round_trip_gives_bit_identical_actions(tmp_path):
    bank = random_bank(2, harmonics=4)
    save_controller(tmp_path / "bank.json", bank, PROBLEM)
    loaded, problem = load_controller(tmp_path / "bank.json")
    assert isinstance(loaded, OscillatorBankController) and problem == PROBLEM
    t = np.arange(PROBLEM.episode_steps) / PROBLEM.control_hz
    assert np.array_equal(loaded.actions(t), bank.actions(t))
    doc = json.loads((tmp_path / "bank.json").read_text())
    assert doc["kind"] == "oscillator_bank" and doc["controller"]["harmonics"] == 4


def test_bank_vector_round_trip():
    x = np.random.default_rng(3).normal(size=OscillatorBankController.dimension(3, True))
    bank = OscillatorBankController.from_vector(x, 3, True)
    assert np.array_equal(bank.to_vector(True), x)
    with pytest.raises(ValueError, match="entries"):
        OscillatorBankController.from_vector(x, 2, True)


# -- the optimiser --------------------------------------------------------------------------------

def test_same_seed_gives_identical_fitness(evaluator):
    a = run_generations(CMAES(SMALL, PROBLEM, seed=3), evaluator, 3)
    b = run_generations(CMAES(SMALL, PROBLEM, seed=3), evaluator, 3)
    c = run_generations(CMAES(SMALL, PROBLEM, seed=4), evaluator, 1)
    assert a == b
    assert a[0] != c[0]
    assert len(a[0]) == 6


def test_does_not_touch_or_depend_on_numpys_global_generator(evaluator):
    np.random.seed(1)
    before = np.random.get_state()
    a = run_generations(CMAES(SMALL, PROBLEM, seed=5), evaluator, 2)
    after = np.random.get_state()
    assert np.array_equal(before[1], after[1]) and before[2:] == after[2:]
    np.random.seed(2)
    b = run_generations(CMAES(SMALL, PROBLEM, seed=5), evaluator, 2)
    assert a == b


def test_pickle_mid_run_continues_identically(evaluator):
    optimizer = CMAES(SMALL, PROBLEM, seed=7)
    run_generations(optimizer, evaluator, 2)
    checkpoint = pickle.dumps(optimizer)
    np.random.seed(99)  # whatever else happens to the global generator in between
    np.random.standard_normal(1000)
    uninterrupted = run_generations(optimizer, evaluator, 2)
    resumed_optimizer = pickle.loads(checkpoint)
    resumed = run_generations(resumed_optimizer, evaluator, 2)
    assert resumed == uninterrupted
    assert np.array_equal(resumed_optimizer.es.mean, optimizer.es.mean)


def test_asked_controllers_lie_within_bounds():
    optimizer = CMAES(CMAConfig(population_size=20, harmonics=1, sigma0=2.0), PROBLEM, seed=0)
    x = np.array([c.to_vector(True) for c in optimizer.ask()])
    assert x.min() >= -1.0 and x.max() <= 1.0
    assert x.min() < -0.9 and x.max() > 0.9  # sigma0 = 2 really reaches the bounds


def test_default_population_is_pycmas_and_presets_exist():
    optimizer = CMAES(CMAConfig(), PROBLEM, seed=0)
    assert optimizer.dimension == 140
    assert optimizer.population_size == 4 + int(3 * math.log(140))
    assert CMAES.PRESETS["pop100"] == {"population_size": 100}
    assert CMAES(CMAConfig(**CMAES.PRESETS["sep"]), PROBLEM, seed=0).es.opts["CMA_diagonal"] is True


def test_tell_checks_its_arguments_and_ranks_failed_trials_last():
    optimizer = CMAES(SMALL, PROBLEM, seed=0)
    controllers = optimizer.ask()
    with pytest.raises(ValueError, match="6 controllers"):
        optimizer.tell(controllers[:3], [0.0] * 3)
    with pytest.raises(ValueError, match="not the one"):
        optimizer.tell(controllers[::-1], [0.0] * 6)
    stats = optimizer.tell(controllers, [1.0, float("nan"), 2.0, 3.0, 0.5, 1.5])
    assert math.isfinite(stats["sigma"]) and stats["mean_fitness"] == pytest.approx(1.6)
    with pytest.raises(RuntimeError):
        optimizer.tell(controllers, [0.0] * 6)


def test_reserved_pycma_options_are_refused():
    with pytest.raises(ValueError, match="seed"):
        CMAConfig(cma_options={"seed": 1})


def test_is_silent_and_writes_no_files(tmp_path, monkeypatch, capfd):
    monkeypatch.chdir(tmp_path)
    optimizer = CMAES(SMALL, PROBLEM, seed=0)
    for _ in range(3):
        controllers = optimizer.ask()
        optimizer.tell(controllers, [float(i) for i in range(len(controllers))])
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    assert list(tmp_path.iterdir()) == []


def test_harness_run_writes_a_best_that_replays_to_its_fitness(tmp_path):
    budget = Budget(60.0)
    result = harness.run("cma", PROBLEM, budget, seed=1, run_dir=tmp_path / "run", evaluator="serial",
                         options=CMAES.SMOKE_OPTIONS)
    assert result.status == "done" and result.generations == 5  # 5 x 6 trials x 2 s = 60 s
    assert result.sim_seconds_used <= budget.sim_seconds
    controller, problem = load_controller(tmp_path / "run" / "best.json")
    assert isinstance(controller, OscillatorBankController)
    env = problem.make_env()
    try:
        assert rollout(env, controller, problem).fitness == result.best_fitness
    finally:
        env.close()
