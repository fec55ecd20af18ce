"""The cross-engine problem: every world in PyBullet and in the MuJoCo twin with the same draws,
the fitness their aggregate, every trial charged, bit-identical serial and on the pool; its
final evaluation in both engines with the transfer both ways; and its bad input, one line."""

import importlib.util
import json
import math
import statistics
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import pytest

from optimizers import Budget, Problem, compare, run
from optimizers.common import load_controller, load_curve
from optimizers.common.trials.cross_engine_final import retention_both_ways
from optimizers.common.trials.evaluation import SerialEvaluator
from optimizers.common.contract.problem import CROSS_ENGINES, PROBLEM_PRESETS, ROBUST_ENV_KWARGS
from optimizers.common.trials.robustness import CONDITIONS, run_suite
from optimizers.common.trials.scenarios import evaluate_on_scenarios, scenario_seeds

pytest.importorskip("mujoco")

ROOT = Path(__file__).resolve().parents[1]

TINY_WORLD = {"start_time": 0.5, "start_noise": [0.02, 0.1], "terrain": "rough", "friction_range": [0.5, 1.1],
              "pushes": 20.0, "push_interval": 0.5}
"""The robust problem's kinds of draws, in a 2 s trial whose start point is taken at 0.5 s."""


@pytest.fixture
def cross_problem():
    """Two worlds a trial, each in both engines: K = 4 trials of 2 s."""
    return Problem(episode_seconds=2.0, env_kwargs=TINY_WORLD, scenarios=4, engines=CROSS_ENGINES)


def _without_wall(curve):
    return [{k: v for k, v in line.items() if k != "wall_seconds"} for line in curve]


def test_the_cross_engine_preset_is_the_robust_world_in_both_engines():
    cross = Problem.preset("cross-engine")
    assert "cross-engine" in PROBLEM_PRESETS
    assert cross.env_kwargs == ROBUST_ENV_KWARGS and cross.engines == ("pybullet", "mujoco")
    assert cross.scenarios == 4 and cross.worlds == 2 and cross.evaluation_seconds == 80.0
    assert Problem.from_dict(cross.to_dict()) == cross
    assert [p.env_kwargs["engine"] for p in cross.engine_problems()] == ["pybullet", "mujoco"]
    assert "engines" not in Problem.preset("robust").to_dict()  # a one-engine run.json as before
    assert not Problem(engines=CROSS_ENGINES, scenarios=2).stochastic  # one flat world, in two engines


def test_a_cross_engine_best_replays_in_one_engine_by_its_engine_keyword(tmp_path, cross_problem):
    """``replay`` and ``export`` with ``--env-kw engine=mujoco`` lay it over a cross-trained best's
    problem (``on_another_world``): that engine's problem, not a refusal."""
    from optimizers.common.gaits.replay import on_another_world

    assert cross_problem.with_env_kwargs(engine="mujoco") == cross_problem.on_engine("mujoco")
    assert cross_problem.with_env_kwargs(engine="mujoco", friction=0.5).env_kwargs["friction"] == 0.5
    with pytest.raises(ValueError, match="must be one of this problem's engines"):
        cross_problem.with_env_kwargs(engine="bullet")
    run("cma", cross_problem, Budget(16.0), seed=0, run_dir=tmp_path / "r", evaluator="serial",
        options={"population_size": 2, "harmonics": 2})
    controller, made_for = load_controller(tmp_path / "r" / "best.json")
    assert made_for == cross_problem
    assert on_another_world(controller, made_for, {"engine": "mujoco"}) == cross_problem.on_engine("mujoco")


@pytest.mark.parametrize("seed", [3, 10**9 + 7])
def test_both_engines_draw_the_same_world_from_a_seed(seed):
    envs = {e: gym.make("humanoid_crawl_env:HumanoidCrawl-v0", engine=e, **TINY_WORLD).unwrapped for e in CROSS_ENGINES}
    try:
        for env in envs.values():
            env.reset(seed=seed)
        pybullet, mujoco = envs["pybullet"], envs["mujoco"]
        # the same draws in the same order: friction, the rough patch, the start noise, the pushes' generator
        assert pybullet.np_random.bit_generator.state == mujoco.np_random.bit_generator.state
        assert pybullet.scenario == mujoco.scenario
        assert pybullet._pushes.rng.bit_generator.state == mujoco._pushes.rng.bit_generator.state
    finally:
        for env in envs.values():
            env.close()


def test_an_evaluation_is_each_world_in_each_engine_and_charges_every_trial(cross_problem):
    from optimizers.cma_es import CMAES, CMAConfig

    controller = CMAES(CMAConfig(population_size=2, harmonics=2), cross_problem, seed=0).ask()[0]
    seeds = scenario_seeds(4, 0, cross_problem.worlds)
    with SerialEvaluator(cross_problem) as ev:
        both = evaluate_on_scenarios(ev, [controller], cross_problem, seeds)[0]
    per_engine = {}
    for p in cross_problem.engine_problems():
        with SerialEvaluator(p) as ev:
            per_engine[p.env_kwargs["engine"]] = ev.evaluate([controller] * 2, seeds=seeds)
    means = {e: statistics.fmean(r.fitness for r in results) for e, results in per_engine.items()}
    assert means["pybullet"] != means["mujoco"]  # two engines, not one twice
    assert both.fitness == statistics.fmean(means.values())
    assert both.sim_seconds == cross_problem.evaluation_seconds == 8.0  # 2 worlds x 2 engines x 2 s
    worst = Problem.from_dict({**cross_problem.to_dict(), "engine_aggregate": "min"})
    with SerialEvaluator(worst) as ev:
        assert evaluate_on_scenarios(ev, [controller], worst, seeds)[0].fitness == min(means.values())


@pytest.mark.parametrize("entry", ["ga:integral", "cma"])
def test_a_cross_engine_run_is_bit_identical_serial_and_on_the_pool(tmp_path, cross_problem, entry):
    options = {"population_size": 4, "survivors": 2, "offspring_per_survivor": 1} if entry.startswith("ga") \
        else {"population_size": 4, "harmonics": 2}
    kw = dict(problem=cross_problem, budget=Budget(64.0), seed=2, options=options)
    result = run(entry, run_dir=tmp_path / "s", evaluator="serial", **kw)
    run(entry, run_dir=tmp_path / "p", evaluator="process", workers=2, **kw)
    curve = load_curve(tmp_path / "s")
    assert _without_wall(curve) == _without_wall(load_curve(tmp_path / "p"))
    assert (tmp_path / "s" / "best.json").read_text() == (tmp_path / "p" / "best.json").read_text()
    assert len(curve) >= 2 and result.sim_seconds_used == curve[-1]["sim_seconds"] <= 64.0
    assert load_controller(tmp_path / "s" / "best.json")[1] == cross_problem


def test_the_final_evaluation_runs_the_suite_in_both_engines_and_the_transfer_both_ways(tmp_path, cross_problem):
    out = tmp_path / "cmp"
    compare(["cma"], cross_problem, Budget(16.0), [0], out, options={"cma": {"population_size": 2, "harmonics": 2}},
            evaluator="serial", suite_episodes=1, final_episodes=2)
    final = json.loads((out / "cma-seed0" / "final.json").read_text())
    engines = final["engines"]
    assert list(engines) == list(CROSS_ENGINES) and final["episodes"] == 2
    assert final["fitness"] == statistics.fmean(engines[e]["fitness"] for e in CROSS_ENGINES)
    assert final["transfer"]["pybullet->mujoco"] == engines["mujoco"]["fitness"] / engines["pybullet"]["fitness"]
    assert final["transfer"]["both_ways"] == min(final["transfer"]["pybullet->mujoco"],
                                                 final["transfer"]["mujoco->pybullet"])
    # each engine's suite is the one-engine suite of the same best there, bit for bit
    controller, _ = load_controller(out / "cma-seed0" / "best.json")
    mujoco = cross_problem.on_engine("mujoco")
    with SerialEvaluator(mujoco) as ev:
        alone = run_suite(controller, mujoco, ev, 1)
    assert engines["mujoco"]["suite"] == alone["conditions"]
    assert list(final["suite"]) == list(CONDITIONS)
    assert final["suite"]["rough"]["fitness"] == statistics.fmean(engines[e]["suite"]["rough"]["fitness"]
                                                                  for e in CROSS_ENGINES)
    assert "Robustness suite" in (out / "summary.md").read_text()
    # the summary's table of both engines: each engine's measures and the retentions both ways, as in final.json
    row = json.loads((out / "summary.json").read_text())[0]
    assert row["engine_mujoco_robust_fitness_median"] == engines["mujoco"]["robust_fitness"]
    assert row["engine_pybullet_fitness_median"] == engines["pybullet"]["fitness"]
    assert row["both_ways_final_median"] == final["transfer"]["both_ways"]
    assert row["both_ways_robust_median"] == final["robust_transfer"]["both_ways"]
    table = (out / "summary.md").read_text().split("Both engines", 1)[1]
    assert "| final fitness in pybullet | final fitness in mujoco |" in table
    assert 'id="both-engines"' in (out / "report.html").read_text()
    # the campaign's survivor page (experiments/robust-paper-scale/survivor.py): replay --nominal in each
    # engine is the suite's nominal trial (else it refuses), the strips stacked, the suite tabled
    spec = importlib.util.spec_from_file_location("survivor", ROOT / "experiments/robust-paper-scale/survivor.py")
    survivor = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(survivor)
    none = tmp_path / "none"
    assert survivor.main(["--flat", str(none), "--robust", str(none), "--cross", str(out), "--out", str(tmp_path)]) == 0
    page = (tmp_path / "survivor.md").read_text()
    assert "cross-engine `cma`, cma-seed0" in page
    assert f"| rough | {engines['pybullet']['suite']['rough']['fitness']:.4g} | " in page
    import imageio.v3 as iio

    strips = iio.imread(tmp_path / "survivor.png")
    assert strips.shape[0] == 2 * 240 and strips.shape[1] == survivor.STRIP_FRAMES * 320


def test_retention_both_ways_is_the_least_ratio():
    both = retention_both_ways({"pybullet": 2.0, "mujoco": 1.0})
    assert both == {"pybullet->mujoco": 0.5, "mujoco->pybullet": 2.0, "both_ways": 0.5}
    one_only = retention_both_ways({"pybullet": 0.0, "mujoco": 1.0})  # walks in MuJoCo only: kept nothing
    assert one_only["both_ways"] == 0.0 and math.isnan(one_only["pybullet->mujoco"])
    assert math.isnan(retention_both_ways({"pybullet": 0.0, "mujoco": 0.0})["both_ways"])


def test_bad_cross_engine_problems_are_refused_by_name():
    with pytest.raises(ValueError, match="drop the env keyword engine='mujoco'"):
        Problem.preset("cross-engine", env_kwargs={"engine": "mujoco"})
    with pytest.raises(ValueError, match="must be a multiple of the 2 engines"):
        Problem.preset("cross-engine", scenarios=3)
    with pytest.raises(ValueError, match="engine_aggregate must be one of"):
        Problem.preset("cross-engine", engine_aggregate="max")
    with pytest.raises(ValueError, match="needs a cross-engine problem"):
        Problem(engine_aggregate="min")
    with pytest.raises(ValueError, match="two or more different engines"):
        Problem(engines=("pybullet", "pybullet"))


def _cli(*args, prelude=""):
    code = f"import sys; {prelude}from optimizers.common.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True, timeout=300)


RUN = ("run", "cma", "--problem", "cross-engine", "--budget", 8, "--evaluator", "serial", "--no-progress")


@pytest.mark.parametrize("env_kw, says", [
    ("engine=mujoco", "plays every world in each of pybullet, mujoco: drop the env keyword engine='mujoco'"),
    ("render_mode=human", "needs env keywords every engine has (pybullet, mujoco); engine 'mujoco' refuses"),
    ("colour=3", "'colour': 3}: HumanoidCrawlBodyEnv.__init__() got an unexpected keyword argument 'colour'"),
])
def test_an_env_keyword_one_engine_lacks_ends_in_one_line(tmp_path, env_kw, says):
    out = _cli(*RUN, "--env-kw", env_kw, "--out", tmp_path / "r")
    assert out.returncode == 2 and out.stderr.count("\n") == 1 and says in out.stderr, out.stderr
    assert "environment creator" not in out.stderr  # no engine has it: named once, not as one engine's lack
    assert not (tmp_path / "r").exists()


def test_without_mujoco_the_cross_engine_problem_ends_in_one_line(tmp_path):
    out = _cli(*RUN, "--out", tmp_path / "r", prelude="sys.modules['mujoco'] = None; ")  # as if not installed
    assert out.returncode == 2 and out.stderr.count("\n") == 1, out.stderr
    assert "the cross-engine problem needs every engine of pybullet, mujoco, and 'mujoco' is not installed" \
        in out.stderr, out.stderr
    assert "pip install 'humanoid-crawl[mujoco]'" in out.stderr and not (tmp_path / "r").exists()


def test_a_cross_trained_best_is_not_transferred_again(tmp_path, cross_problem):
    from optimizers.common.running.transfer import transfer_folder

    compare(["cma"], cross_problem, Budget(16.0), [0], tmp_path,
            options={"cma": {"population_size": 2, "harmonics": 2}}, evaluator="serial", suite_episodes=1,
            final_episodes=1)
    done, errors = transfer_folder(tmp_path / "cma-seed0", "mujoco")
    assert done == {} and "final.json holds each engine's measures" in errors["cma-seed0"]


def test_a_malformed_cross_engine_final_json_is_refused_by_name(tmp_path):
    from optimizers.common.storage.run_files import RunFileError, read_final

    good = {"fitness": 1e-4, "distance": 1.0, "energy": 100.0, "efficiency": 1e-4,
            "engines": {"pybullet": {"fitness": 1e-4, "suite": {"nominal": {"fitness": 1e-4}}}},
            "transfer": {"both_ways": float("nan")}}
    (tmp_path / "final.json").write_text(json.dumps(good))
    assert read_final(tmp_path)["engines"]["pybullet"]["fitness"] == 1e-4
    for bad, says in [({"engines": {"mujoco": 3}}, "engines.mujoco must be an object"),
                      ({"engines": {"mujoco": {"fitness": "x"}}}, "engines.mujoco: field 'fitness'"),
                      ({"engines": {"mujoco": {"fitness": 1.0, "suite": {"rough": {}}}}},
                       "engines.mujoco.suite.rough: field 'fitness' is missing"),
                      ({"transfer": {"both_ways": "high"}}, "transfer: field 'both_ways'")]:
        (tmp_path / "final.json").write_text(json.dumps({**good, **bad}))
        with pytest.raises(RunFileError, match=says):
            read_final(tmp_path)
