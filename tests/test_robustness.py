"""Varied worlds in the problem and the harness: problem presets, K training scenarios (common
random numbers, charged), the GA on a stochastic problem, the robustness suite in every final
evaluation, and `humanoid-crawl evaluate`."""

import json
import shutil
import subprocess
import sys

import pytest

from optimizers import Budget, Problem, compare, run
from optimizers.common import load_controller, load_curve
from optimizers.common.trials.evaluation import ProcessEvaluator, SerialEvaluator
from optimizers.common.contract.problem import PROBLEM_PRESETS, ROBUST_ENV_KWARGS
from optimizers.common.trials.robustness import CONDITIONS, FINAL_SEED_BASE, SUITE_SEED_BASE, run_suite, suite_trials
from optimizers.common.running.comparison import recorded_final_seed_base
from optimizers.common.storage.provenance import cpu_class
from optimizers.common.running.runner import RunSpec, plan
from optimizers.common.trials.scenarios import MAX_RUN_SEED, TRAINING_SEED_LIMIT, mean_result, scenario_seeds


@pytest.fixture
def varied_problem():
    """A 2 s trial with nudged starts and pushes: trials differ by seed, K = 2."""
    return Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5, "start_noise": 0.02, "pushes": 20.0,
                                                     "push_interval": 0.5}, scenarios=2)


def _without_wall(curve):
    return [{k: v for k, v in line.items() if k != "wall_seconds"} for line in curve]


def test_problem_presets():
    paper, robust = Problem.preset("paper"), Problem.preset("robust")
    assert paper == Problem() and not paper.stochastic and "scenarios" not in paper.to_dict()
    assert robust.env_kwargs == ROBUST_ENV_KWARGS and robust.scenarios == 3 and robust.stochastic
    assert Problem.from_dict(robust.to_dict()) == robust
    assert robust.evaluation_seconds == 60.0
    tweaked = Problem.preset("robust", env_kwargs={"pushes": 5.0}, scenarios=2, fitness="distance")
    assert tweaked.env_kwargs["pushes"] == 5.0 and tweaked.env_kwargs["terrain"] == "rough" and tweaked.scenarios == 2
    assert Problem(env_kwargs={"terrain": "slope"}).stochastic is False  # a slope draws nothing
    with pytest.raises(ValueError, match="problem must be one of paper, robust"):
        Problem.preset("hard")
    with pytest.raises(ValueError, match="scenarios must be an integer in 1..100"):
        Problem(scenarios=0)
    assert set(PROBLEM_PRESETS) == {"paper", "robust", "cross-engine"}


def test_safe_efficiency_turns_the_injury_tally_on():
    problem = Problem(fitness="safe_efficiency")
    assert problem.env_kwargs["injury"] is True
    with pytest.raises(ValueError, match="needs the env's injury tally"):
        Problem(fitness="safe_efficiency", env_kwargs={"injury": False})


def test_a_run_on_safe_efficiency_is_judged_with_injury_charged(tmp_path):
    """The GA evolves on distance / (energy + k + injury): its best scores below its plain
    efficiency by the injury it took, the saved problem keeps the fitness and the tally, and the
    best replays to the fitness the run reported."""
    from optimizers import rollout

    problem = Problem(episode_seconds=4.0, env_kwargs={"start_time": 0.5}, fitness="safe_efficiency")
    result = run("ga", problem, Budget(48.0), seed=0, run_dir=tmp_path / "r", evaluator="serial",
                 options={"population_size": 4, "survivors": 2, "offspring_per_survivor": 1})
    assert 0 < result.best["fitness"] < result.best["efficiency"]
    controller, saved = load_controller(tmp_path / "r" / "best.json")
    assert saved.fitness == "safe_efficiency" and saved.env_kwargs["injury"] is True
    env = saved.make_env()
    try:
        assert rollout(env, controller, saved, seed=0).to_dict() == result.best
    finally:
        env.close()


def test_scenario_seeds_are_common_per_generation_new_each_generation_and_held_out():
    a = scenario_seeds(0, 3, 4)
    assert a == scenario_seeds(0, 3, 4) and len(set(a)) == 4
    assert scenario_seeds(0, 4, 4) != a and scenario_seeds(1, 3, 4) != a
    everything = {s for run_seed in range(5) for g in range(200) for s in scenario_seeds(run_seed, g, 3)}
    assert max(everything) < TRAINING_SEED_LIMIT
    held_out = {seed for _, _, seed in suite_trials(Problem(), 10)}
    assert min(held_out) >= SUITE_SEED_BASE > TRAINING_SEED_LIMIT


def test_no_run_and_no_comparison_file_can_reach_the_held_out_seeds(tmp_path):
    # a run's environments are reset with its seed + i (SB3's rule): a seed near 10^9 would train
    # on the final evaluation's first worlds
    assert plan(RunSpec("ppo", Problem(), Budget(600.0), MAX_RUN_SEED)).spec.seed == MAX_RUN_SEED
    for seed in (MAX_RUN_SEED + 1, TRAINING_SEED_LIMIT, -1, True, 1.5):
        with pytest.raises(ValueError, match="seed must be an integer in 0..998,999,999"):
            run("random_search", Problem(), Budget(8.0), seed=seed, run_dir=tmp_path / "r")
    assert not (tmp_path / "r").exists()
    with pytest.raises(ValueError, match="final_seed_base must be an integer in 1,000,000,000.."):
        compare(["random_search"], Problem(), Budget(8.0), [0], tmp_path / "c", final_seed_base=0)
    (tmp_path / "c").mkdir()
    (tmp_path / "c" / "comparison.json").write_text(json.dumps({"final_seed_base": 7}))  # a file someone sent
    with pytest.raises(ValueError, match=r"comparison.json: final_seed_base must be .* got 7"):
        recorded_final_seed_base(tmp_path / "c" / "random_search-seed0")
    (tmp_path / "c" / "comparison.json").write_text(json.dumps({}))  # made before the key existed
    assert recorded_final_seed_base(tmp_path / "c" / "random_search-seed0") == TRAINING_SEED_LIMIT


def test_k_scenarios_charge_k_trials_and_the_fitness_is_their_mean(tmp_path, varied_problem):
    result = run("random_search", varied_problem, Budget(32.0), seed=5, run_dir=tmp_path / "r",
                 options={"batch_size": 4}, evaluator="serial")
    curve = load_curve(tmp_path / "r")
    assert [c["sim_seconds"] for c in curve] == [16.0, 32.0]  # 4 controllers x K = 2 x 2 s per generation
    assert result.sim_seconds_used == 32.0
    # the best's reported fitness is the mean over its generation's two worlds, which every
    # controller of that generation met (common random numbers)
    best = json.loads((tmp_path / "r" / "best.json").read_text())
    controller, problem = load_controller(tmp_path / "r" / "best.json")
    generation = next(i for i, c in enumerate(curve) if c["batch_best"] == best["result"]["fitness"])
    seeds = scenario_seeds(5, generation, 2)
    with SerialEvaluator(problem) as ev:
        trials = ev.evaluate([controller, controller], seeds=seeds)
        other = ev.evaluate([controller, controller], seeds=scenario_seeds(5, generation + 1, 2))
    assert trials[0].fitness != trials[1].fitness  # two different worlds
    assert mean_result(trials).fitness == best["result"]["fitness"]
    assert mean_result(other).fitness != best["result"]["fitness"]


@pytest.mark.parametrize("entry", ["ga", "ga:sensory"])
def test_a_k_scenario_run_is_bit_identical_serial_and_on_the_pool(tmp_path, varied_problem, entry):
    problem = varied_problem.with_env_kwargs(contact_sensors=True) if entry == "ga:sensory" else varied_problem
    kw = dict(problem=problem, budget=Budget(32.0), seed=1, options={"population_size": 4, "survivors": 2,
                                                                     "offspring_per_survivor": 1})
    run(entry, run_dir=tmp_path / "s", evaluator="serial", **kw)
    run(entry, run_dir=tmp_path / "p", evaluator="process", workers=2, **kw)
    assert _without_wall(load_curve(tmp_path / "s")) == _without_wall(load_curve(tmp_path / "p"))
    assert (tmp_path / "s" / "best.json").read_text() == (tmp_path / "p" / "best.json").read_text()
    if entry == "ga:sensory":  # closed loop: its trials read the varied worlds through its sensors
        best = json.loads((tmp_path / "s" / "best.json").read_text())
        assert best["kind"] == "sensory_oscillator_graph" and best["controller"]["sensor_edges"]


class _Stopped(BaseException):
    """Stands for a kill: raised right after a checkpoint is written."""


@pytest.mark.parametrize("entry", ["ga:sensory", "cma"])
def test_a_k_scenario_run_stopped_after_a_checkpoint_resumes_to_the_uninterrupted_result(
        tmp_path, varied_problem, entry, monkeypatch):
    """A generation's K worlds come from the run's seed and the generation's number, not from a
    generator a restart would lose: stopped after its second checkpoint and run again, a run on
    a varied world (closed loop for ``ga:sensory``) ends with the curve and best of a run that
    never stopped. The campaigns on the robust problem resume this way."""
    from optimizers.common.running import runner

    options = ({"population_size": 4, "survivors": 2, "offspring_per_survivor": 1} if entry == "ga:sensory"
               else {"population_size": 4, "harmonics": 2})
    # 64 s: four generations of 16 s (4 trials x K = 2 worlds x 2 s), so four checkpoints, two after the stop
    kw = dict(problem=varied_problem.with_env_kwargs(contact_sensors=True), budget=Budget(64.0), seed=2,
              options=options, evaluator="serial")
    save, saves, stop_at = runner._save_checkpoint, [], {2}

    def counted_save(path, state):  # counts each folder's checkpoints; stops "cut" once, at its second
        save(path, state)
        saves.append(path.parent.name)
        if path.parent.name == "cut" and saves.count("cut") in stop_at:
            stop_at.clear()
            raise _Stopped

    monkeypatch.setattr(runner, "_save_checkpoint", counted_save)
    run(entry, run_dir=tmp_path / "whole", **kw)
    with pytest.raises(_Stopped):
        run(entry, run_dir=tmp_path / "cut", **kw)
    assert not (tmp_path / "cut" / "result.json").exists()
    run(entry, run_dir=tmp_path / "cut", **kw)
    whole = load_curve(tmp_path / "whole")
    assert saves.count("whole") >= 4, "the run must go on after the stop for the test to mean anything"
    assert saves.count("cut") == saves.count("whole"), "the second call resumed from the checkpoint"
    assert _without_wall(load_curve(tmp_path / "cut")) == _without_wall(whole)
    assert (tmp_path / "cut" / "best.json").read_text() == (tmp_path / "whole" / "best.json").read_text()


def test_the_ga_re_evaluates_survivors_only_on_a_stochastic_problem(varied_problem):
    from optimizers.oscillator_ga import GAConfig, OscillatorGA

    config = GAConfig(population_size=4, survivors=2, offspring_per_survivor=1)
    for problem, reevaluates in ((varied_problem, True), (Problem(), False)):
        ga = OscillatorGA(config, problem, seed=0)
        first = ga.ask()
        ga.tell(first, [1.0, 4.0, 3.0, 2.0])
        second = ga.ask()
        survivors = [c for c, _ in ga.survivors]
        assert survivors == [first[1], first[2]]
        if reevaluates:  # the survivors again, then their offspring; ranked on the new fitness
            assert second[:2] == survivors and len(second) == 4
            ga.tell(second, [0.5, 0.1, 9.0, 0.2])
            assert [f for _, f in ga.survivors] == [9.0, 0.5]
        else:
            assert len(second) == 2 and not any(c in survivors for c in second)


def _best_of_a_tiny_run(tmp_path, problem):
    run("random_search", problem, Budget(8.0), seed=0, run_dir=tmp_path / "r", options={"batch_size": 4},
        evaluator="serial")
    return load_controller(tmp_path / "r" / "best.json")[0]


def test_the_suite_holds_every_condition_and_is_the_same_serial_and_on_the_pool(tmp_path, tiny_problem):
    controller = _best_of_a_tiny_run(tmp_path, tiny_problem)
    with SerialEvaluator(tiny_problem) as serial:
        a = run_suite(controller, tiny_problem, serial, episodes=3)
    with ProcessEvaluator(tiny_problem, workers=2) as pool:
        b = run_suite(controller, tiny_problem, pool, episodes=3)
    assert a == b
    assert list(a["conditions"]) == list(CONDITIONS)
    drawn = {"nudge_1e-3", "nudge_1e-2", "rough", "pushes"}
    assert {n: c["episodes"] for n, c in a["conditions"].items()} == {n: 3 if n in drawn else 1 for n in CONDITIONS}
    values = sorted(c["fitness"] for n, c in a["conditions"].items() if n != "nominal")
    assert a["robust_fitness"] == pytest.approx((values[3] + values[4]) / 2)
    assert a["retention"] == pytest.approx(a["robust_fitness"] / a["conditions"]["nominal"]["fitness"])
    # a condition changes one thing of the nominal world: the slopes differ from it and each other
    fitness = {n: c["fitness"] for n, c in a["conditions"].items()}
    assert len({fitness["nominal"], fitness["slope_up_5"], fitness["slope_down_5"]}) == 3


def test_the_suite_starts_from_the_problems_nominal_world(varied_problem):
    for condition, problem, _ in suite_trials(varied_problem, 2):
        kwargs = problem.env_kwargs
        assert kwargs["start_time"] == 0.5 and problem.scenarios == 1
        if condition != "pushes":
            assert "pushes" not in kwargs
        if condition == "nominal":
            assert not problem.stochastic


def test_compare_puts_the_suite_in_every_final_evaluation_and_the_table(tmp_path, tiny_problem):
    out = tmp_path / "cmp"
    comparison = compare(["random_search", "cma"], tiny_problem, Budget(16.0), [0], out,
                         options={"random_search": {"batch_size": 4}, "cma": {"population_size": 4}},
                         evaluator="serial", suite_episodes=2)
    assert not comparison.failed
    for name in ("random_search-seed0", "cma-seed0"):
        final = json.loads((out / name / "final.json").read_text())
        assert list(final["suite"]) == list(CONDITIONS) and final["suite_episodes"] == 2
        assert final["suite"]["nominal"]["fitness"] == final["fitness"]  # the paper's world is the nominal one
    table = (out / "summary.md").read_text()
    assert "Robustness suite" in table and "| random_search |" in table and "| cma |" in table
    suite_header = next(line for line in table.splitlines() if "retention [IQR]" in line)
    assert suite_header.split(" | ")[1:len(CONDITIONS) + 1] == list(CONDITIONS)  # nominal first: retention's base
    rows = json.loads((out / "summary.json").read_text())
    assert {"robust_fitness_median", "retention_median", "suite_rough_median"} <= set(rows[0])
    assert all(r["suite_nominal_median"] == r["fitness_median"] for r in rows)


def _cli(*args, check=True):
    out = subprocess.run([sys.executable, "-m", "optimizers.common.cli", *map(str, args)], capture_output=True,
                         text=True, timeout=600)
    if check:
        assert out.returncode == 0, out.stderr
    return out


@pytest.mark.slow
def test_evaluate_runs_the_suite_again_on_finished_runs(tmp_path, tiny_problem):
    out = tmp_path / "cmp"
    compare(["random_search"], tiny_problem, Budget(8.0), [0, 1], out, options={"random_search": {"batch_size": 4}},
            evaluator="serial", suite_episodes=2)
    before = json.loads((out / "random_search-seed0" / "final.json").read_text())
    (out / "random_search-seed0" / "final.json").unlink()
    (out / "random_search-seed1" / "final.json").write_text('{"fitness": 1.0}\n')  # an old-style final.json
    shutil.copytree(out / "random_search-seed1", out / "unfinished")
    (out / "unfinished" / "result.json").unlink()
    done = _cli("evaluate", out, "--suite-episodes", 2, "--workers", 2, check=False)
    assert done.returncode == 1 and "unfinished: not finished" in done.stderr  # reported; the others evaluated
    assert json.loads((out / "random_search-seed0" / "final.json").read_text()) == before  # bit-identical on the pool
    assert "suite" in json.loads((out / "random_search-seed1" / "final.json").read_text())
    assert "Robustness suite" in done.stdout and "retention" in done.stdout
    one = _cli("evaluate", out / "random_search-seed0", "--suite-episodes", 2, "--evaluator", "serial")
    assert "random_search-seed0: fitness" in one.stdout
    assert json.loads((out / "random_search-seed0" / "final.json").read_text()) == before
    bad = _cli("evaluate", tmp_path / "nothing-here", check=False)
    assert bad.returncode == 2 and "neither a run folder nor holds any" in bad.stderr


def test_the_robust_problem_from_the_command_line_and_toml(tmp_path):
    _cli("run", "random_search", "--problem", "robust", "--scenarios", 2, "--episode-seconds", 2,
         "--env-kw", "start_time=0.5", "--budget", 8, "--option", "batch_size=2", "--evaluator", "serial",
         "--out", tmp_path / "r", "--no-progress")
    problem = json.loads((tmp_path / "r" / "run.json").read_text())["problem"]
    assert problem["scenarios"] == 2 and problem["env_kwargs"] == {**ROBUST_ENV_KWARGS, "start_time": 0.5}
    (tmp_path / "c.toml").write_text('problem = "robust"\nscenarios = 1\nepisode_seconds = 2\nbudget = 4\n'
                                     '[env_kwargs]\nstart_time = 0.5\n')
    _cli("run", "random_search", "--config", tmp_path / "c.toml", "--option", "batch_size=2", "--evaluator", "serial",
         "--out", tmp_path / "t", "--no-progress")
    problem = json.loads((tmp_path / "t" / "run.json").read_text())["problem"]
    assert problem["env_kwargs"]["terrain"] == "rough" and "scenarios" not in problem
    bad = _cli("run", "random_search", "--problem", "hard", check=False)
    assert bad.returncode == 2 and "invalid choice: 'hard'" in bad.stderr


def test_k_scenarios_on_a_world_that_draws_nothing_is_refused():
    with pytest.raises(ValueError, match="scenarios=3 needs a world that differs by reset seed"):
        Problem(scenarios=3)
    with pytest.raises(ValueError, match="would be the same trial"):
        Problem(env_kwargs={"terrain": "slope", "start_noise": [0.0, 0.0]}, scenarios=2)
    assert Problem(env_kwargs={"start_noise": [0.0, 0.1]}, scenarios=2).stochastic
    assert not Problem(env_kwargs={"start_noise": (0.0,)}).stochastic


@pytest.mark.parametrize("varied", [False, True])
def test_a_version_3_checkpoint_resumes_only_where_seeds_change_nothing(tmp_path, tiny_problem, varied_problem,
                                                                         varied):
    """Version 3 trained on reset seed 0 only: on a deterministic problem its trials are this
    version's, so it resumes; on a varied one it would mix two protocols, so it is refused."""
    import pickle

    from optimizers.common.running.runner import RunRefused, _save_checkpoint
    from optimizers.common.storage.signing import verify

    problem = varied_problem if varied else tiny_problem
    kw = dict(problem=problem, seed=0, run_dir=tmp_path / "r", options={"batch_size": 2}, evaluator="serial")
    run("random_search", budget=Budget(16.0), **kw)
    checkpoint = tmp_path / "r" / "checkpoint.pkl"
    state = pickle.loads(verify(checkpoint.read_bytes(), "test"))
    _save_checkpoint(checkpoint, pickle.dumps({**state, "version": 3}))
    (tmp_path / "r" / "result.json").unlink()  # unfinished: the next command resumes it
    if varied:
        with pytest.raises(RunRefused, match="from another version"):
            run("random_search", budget=Budget(16.0), **kw)
    else:
        assert run("random_search", budget=Budget(16.0), **kw).sim_seconds_used == 16.0


@pytest.mark.slow
def test_a_resumed_comparison_reuses_a_final_evaluation_made_by_the_same_protocol_of_the_same_files(tmp_path, tiny_problem):
    out = tmp_path / "cmp"
    args = (["random_search"], tiny_problem, Budget(8.0), [0], out)
    kwargs = {"options": {"random_search": {"batch_size": 4}}, "evaluator": "serial", "suite_episodes": 1}
    compare(*args, **kwargs)
    path = out / "random_search-seed0" / "final.json"
    before = json.loads(path.read_text())
    assert before["protocol"]["files"]["best.json"] and before["protocol"]["suite_episodes"] == 1
    assert before["protocol"]["machine"]["cpu_class"] == cpu_class()
    stamp = path.stat().st_mtime_ns
    compare(*args, **kwargs)  # resumed: the run and its final evaluation are reused as they are
    assert path.stat().st_mtime_ns == stamp
    compare(*args, **{**kwargs, "suite_episodes": 2})  # another protocol: evaluated again
    assert json.loads(path.read_text())["protocol"]["suite_episodes"] == 2
    made = json.loads(path.read_text())
    for part, key, other in (("files", "best.json", "0" * 64), ("machine", "cpu_class", "no such CPU"), ("code", "sha256", "0" * 64)):
        doc = json.loads(json.dumps(made))
        doc["protocol"][part][key] = other  # as if made for another best.json, on another CPU, by other code
        path.write_text(json.dumps(doc))
        compare(*args, **{**kwargs, "suite_episodes": 2})
        assert json.loads(path.read_text()) == made  # evaluated again, bit for bit


def test_a_final_evaluations_protocol_covers_the_files_its_best_json_names(tmp_path, tiny_problem):
    from optimizers.common.running.comparison import final_protocol

    (tmp_path / "best.json").write_text(json.dumps({"policy": "w.pt", "elsewhere": "../w.pt", "absent": "x.pt",
                                                    "nested": {"files": ["n.npz"]}}))
    (tmp_path / "w.pt").write_bytes(b"weights")
    (tmp_path / "n.npz").write_bytes(b"statistics")
    first = final_protocol(tmp_path, tiny_problem, 1, 10, FINAL_SEED_BASE)
    assert sorted(first["files"]) == ["best.json", "n.npz", "w.pt"]  # only plain names of files beside it
    (tmp_path / "w.pt").write_bytes(b"other weights")
    assert final_protocol(tmp_path, tiny_problem, 1, 10, FINAL_SEED_BASE)["files"]["w.pt"] != first["files"]["w.pt"]
    assert final_protocol(tmp_path, tiny_problem, 1, 10, FINAL_SEED_BASE + 1) != first
    assert final_protocol(tmp_path, tiny_problem, 1, 10, FINAL_SEED_BASE, on_ray=True)["machine"]["evaluator"] == "ray"
    assert first["code"]["packages"]["pybullet"] and len(first["code"]["sha256"]) == 64
