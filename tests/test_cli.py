"""The humanoid-crawl command line: what a newcomer types, and one clear line for bad input."""

import argparse
import json
import shutil
import subprocess
import sys

import imageio.v2 as imageio
import numpy as np
import pytest

from conftest import EXAMPLES
from optimizers import Problem
from optimizers.common import load_controller
from optimizers.common.cli import COMMANDS, build_parser

ROOT = EXAMPLES.parent
CLI = [sys.executable, "-m", "optimizers.common.cli"]  # the example plugin is installed for the tests (conftest)


def cli(*args, cwd=None):
    return subprocess.run(CLI + list(args), capture_output=True, text=True, cwd=cwd)


def test_the_parser_has_every_command_and_each_has_a_handler():
    [sub] = [a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)]
    assert set(sub.choices) == {"list", "describe", "run", "compare", "replay", "plot", "summary", "report", "sweep", "transfer", "evaluate", "bench", "export", "library", "courses"}
    assert set(sub.choices) == set(COMMANDS)


def test_list_shows_optimizers_with_descriptions():
    out = cli("list")
    assert out.returncode == 0, out.stderr
    assert "random_search  Random search over 1 Hz sine gaits" in out.stdout
    for name in ("ga", "cma", "ppo", "sac"):
        assert f"\n{name} " in "\n" + out.stdout


@pytest.mark.parametrize("args, message", [
    (["run", "nope"], "unknown optimizer 'nope'; available:"),
    (["run", "random_search", "--budget", "-5"], "budget must be a positive number"),
    (["run", "random_search", "--budget", "lots"], "budget must be one of ['paper', 'quick', 'smoke']"),
    (["run", "random_search", "--option", "batch=3"], "unknown option(s) ['batch']"),
    (["replay", "missing.json"], "controller file not found: missing.json"),
    (["compare"], "name at least one optimizer"),
    (["run", "random_search", "--config", "missing.toml"], "config file not found"),
    (["run", "random_search", "--env-kw", "frictio=0.5"], "bad environment keywords {'frictio': 0.5}"),
    (["run", "ga", "--budget", "600"], "too small for one generation of 100 trials of 20 s (2000 sim s); the "
                                        "smallest budget that fits is 2000 sim s"),
    (["describe", "nope"], "unknown optimizer 'nope'"),
    (["bench", "--seconds", "0.5"], "--seconds must be a whole number of simulated seconds, at least 1"),
    (["bench", "--seconds", "1.5"], "--seconds must be a whole number"),
    (["bench", "--repeats", "0"], "--repeats must be at least 1"),
    (["run", "cma", "--option", "bounds=5"], "CMAConfig(bounds=5) failed: TypeError"),
    (["run", "ga:distance", "--fitness", "efficiency"], "ga:distance is meant for fitness 'distance'"),
    (["run", "random_search", "--episode-seconds", "0.01"], "whole number of control steps"),
    (["run", "random_search", "--episode-seconds", "2"], "episode_seconds must be longer than the env's start_time"),
    (["run", "random_search", "--episode-seconds", "1e5"], "episode_seconds must be <= 600 s"),
    (["run", "random_search", "--env-kw", "self_collision=\"no\""], "self_collision must be True or False"),
    (["run", "random_search", "--env-kw", "joint_strength=1e300"], "joint_strength must be finite, >= 0 and <= 1000"),
    (["compare", "random_search", "--final-episodes", "0"], "final_episodes must be an integer in 1..100"),
])
def test_bad_values_give_one_clear_line(tmp_path, args, message):
    out = cli(*args, cwd=tmp_path)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [f"humanoid-crawl: error: {out.stderr.split('error: ', 1)[1].strip()}"]
    assert message in out.stderr
    assert "Traceback" not in out.stderr


def test_a_refused_run_leaves_its_folder_free(tmp_path):
    assert cli("run", "ga", "--budget", "600", "--out", "r", cwd=tmp_path).returncode == 2
    assert not (tmp_path / "r" / "run.json").exists()


def test_corrupt_controller_file_is_one_clear_line(tmp_path):
    (tmp_path / "best.json").write_text("{not json")
    out = cli("replay", str(tmp_path / "best.json"), "--gif", str(tmp_path / "g.gif"))
    assert out.returncode == 2 and "is not valid JSON" in out.stderr and "Traceback" not in out.stderr


def test_replay_shows_a_gait_on_another_world_and_seed_as_the_evaluator_scores_it(tmp_path):
    from optimizers import Problem, rollout
    from optimizers.common import OscillatorGraph, OscillatorGraphController, save_controller
    from optimizers.common.gaits.replay import replay

    problem = Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5})  # flat, as the paper's
    controller = OscillatorGraphController(OscillatorGraph([1.0, 2.0], [0.0, 0.5], [0, 1, 1], [3, 0, 5],
                                                           [0.5, -0.3, 0.8]))
    save_controller(tmp_path / "best.json", controller, problem)
    flat = replay(tmp_path / "best.json", strip=tmp_path / "flat.png", strip_frames=2)
    rough = [replay(tmp_path / "best.json", strip=tmp_path / f"rough{s}.png", strip_frames=2, seed=s,
                    env_kwargs={"terrain": "rough"}) for s in (0, 3)]
    for seed, measures in zip((0, 3), rough):
        env = problem.with_env_kwargs(terrain="rough").make_env()
        expected = rollout(env, controller, problem.with_env_kwargs(terrain="rough"), seed=seed)
        env.close()
        assert measures["distance"] == expected.distance  # the trial the evaluator would score
    assert len({flat["distance"], rough[0]["distance"], rough[1]["distance"]}) == 3  # another ground each
    assert (tmp_path / "rough0.png").read_bytes() != (tmp_path / "flat.png").read_bytes()
    out = cli("replay", str(tmp_path / "best.json"), "--env-kw", "terrain=rough", "--seed", "3", "--strip",
              str(tmp_path / "cli.png"), "--strip-frames", "2")
    assert out.returncode == 0 and f"distance {rough[1]['distance']:.3f} m" in out.stdout, out.stderr
    for args, message in ((["--env-kw", "terrain=bumpy"], "terrain must be one of 'flat', 'rough', 'slope'"),
                          (["--env-kw", "colour=3"], "unexpected keyword argument 'colour'"),
                          (["--seed", "-1"], "seed must be an integer >= 0")):
        out = cli("replay", str(tmp_path / "best.json"), "--strip", str(tmp_path / "x.png"), *args)
        assert out.returncode == 2 and message in out.stderr and "Traceback" not in out.stderr, out.stderr


def test_replay_refuses_a_world_that_changes_a_closed_loop_controllers_observation(tmp_path):
    from optimizers import Problem
    from optimizers.common import OscillatorGraph, save_controller
    from optimizers.common.gaits.replay import replay
    from optimizers.common.graphs.sensors import CHANNELS
    from optimizers.common.graphs.sensory_graph import SensorLayer, SensoryGraphController

    graph = OscillatorGraph([1.0], [0.0], [0], [3], [0.5])
    layer = SensorLayer([CHANNELS.index("pelvis_pitch")], [0], [0], [False], [0.3])
    save_controller(tmp_path / "best.json", SensoryGraphController(graph, layer), Problem(episode_seconds=2.0,
                    env_kwargs={"start_time": 0.5}))
    with pytest.raises(ValueError, match=r"change the observation from \(53,\) to \(59,\)"):
        replay(tmp_path / "best.json", strip=tmp_path / "s.png", env_kwargs={"contact_sensors": True})
    assert not (tmp_path / "s.png").exists()
    replay(tmp_path / "best.json", strip=tmp_path / "s.png", strip_frames=2, env_kwargs={"terrain": "rough"})
    assert (tmp_path / "s.png").exists()  # another ground, the same observation: it plays


def test_replay_of_a_directed_best_reports_its_own_fitness_and_the_signed_measures(tmp_path):
    """A best evolved for turn_left replays its turn_left score (the one best.json records), with
    the signed yaw change and body-frame displacement that its never-negative score hides."""
    ga = [f"--option={k}={v}" for k, v in {"population_size": 4, "survivors": 2, "offspring_per_survivor": 1}.items()]
    out = cli("run", "ga", "--fitness", "turn_left", "--budget", "8", "--episode-seconds", "2", "--env-kw",
              "start_time=0.5", "--evaluator", "serial", "--no-progress", "--out", str(tmp_path / "r"), *ga)
    assert out.returncode == 0, out.stderr
    best = json.loads((tmp_path / "r" / "best.json").read_text())
    assert best["problem"]["fitness"] == "turn_left"
    out = cli("replay", str(tmp_path / "r" / "best.json"), "--strip", str(tmp_path / "s.png"), "--strip-frames", "2")
    assert out.returncode == 0, out.stderr
    [line] = [x for x in out.stdout.splitlines() if x.startswith("fitness turn_left ")]
    assert f"fitness turn_left {best['result']['fitness']:.4g} rad/(N·m·s); yaw change " in line
    signed = {name: float(line.split(name + " ")[1].split()[0]) for name in ("yaw change", "body forward", "body left")}
    problem = Problem.from_dict(best["problem"])
    env = problem.make_env()
    env.reset(seed=0)
    _, info = env.unwrapped.play(load_controller(tmp_path / "r" / "best.json")[0].actions(
        np.arange(problem.episode_steps) / problem.control_hz))
    env.close()
    assert signed == {"yaw change": round(info["yaw_change"], 3), "body forward": round(info["body_forward"], 3),
                      "body left": round(info["body_left"], 3)}
    plain = cli("run", "random_search", "--budget", "4", "--episode-seconds", "2", "--env-kw", "start_time=0.5",
                "--evaluator", "serial", "--no-progress", "--out", str(tmp_path / "p"), "--option", "batch_size=2")
    assert plain.returncode == 0, plain.stderr
    out = cli("replay", str(tmp_path / "p" / "best.json"), "--strip", str(tmp_path / "p.png"), "--strip-frames", "2")
    assert out.returncode == 0 and "yaw change" not in out.stdout  # the paper's fitness: the line it had


def test_run_from_toml_then_replay_to_gif_and_mp4_then_plot(tmp_path):
    (tmp_path / "run.toml").write_text(
        'budget = 8\nepisode_seconds = 2.0\nevaluator = "serial"\nseed = 4\n'
        '[env_kwargs]\nstart_time = 0.5\n[options.random_search]\nbatch_size = 4\n')
    out = cli("run", "random_search", "--config", str(tmp_path / "run.toml"), "--out", str(tmp_path / "r"),
              "--no-progress")
    assert out.returncode == 0, out.stderr
    spec = json.loads((tmp_path / "r" / "run.json").read_text())
    assert spec["seed"] == 4 and spec["config"]["batch_size"] == 4
    assert spec["problem"]["env_kwargs"] == {"start_time": 0.5}
    best = json.loads((tmp_path / "r" / "best.json").read_text())
    out = cli("replay", str(tmp_path / "r" / "best.json"), "--gif", str(tmp_path / "gait.gif"))
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "gait.gif").read_bytes()[:6] == b"GIF89a"
    assert f"distance {best['result']['distance']:.3f} m" in out.stdout  # replays to what was found
    out = cli("replay", str(tmp_path / "r" / "best.json"), "--mp4", str(tmp_path / "gait.mp4"))
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "gait.mp4").stat().st_size > 1000
    out = cli("replay", str(tmp_path / "r" / "best.json"), "--strip", str(tmp_path / "strip.png"),
              "--strip-frames", "4")
    assert out.returncode == 0, out.stderr
    strip = imageio.imread(tmp_path / "strip.png")
    assert strip.shape[1] == 4 * 320 and strip.shape[0] == 240  # four 320 x 240 frames side by side
    assert cli("replay", str(tmp_path / "r" / "best.json"), "--strip", str(tmp_path / "s.gif")).returncode == 2
    out = cli("replay", str(tmp_path / "r" / "best.json"), "--gif", str(tmp_path / "both.gif"), "--strip",
              str(tmp_path / "both.png"), "--strip-frames", "4")  # one trial, both files: the same as one each
    assert out.returncode == 0 and f"wrote {tmp_path / 'both.gif'} and {tmp_path / 'both.png'}" in out.stdout
    assert (tmp_path / "both.gif").read_bytes() == (tmp_path / "gait.gif").read_bytes()
    assert (tmp_path / "both.png").read_bytes() == (tmp_path / "strip.png").read_bytes()
    out = cli("replay", str(tmp_path / "r" / "best.json"), "--gif", str(tmp_path / "a.gif"), "--mp4",
              str(tmp_path / "a.mp4"))
    assert out.returncode == 2 and "choose one of --gif and --mp4" in out.stderr
    out = cli("plot", str(tmp_path / "r"), "--out", str(tmp_path / "c.png"))
    assert out.returncode == 0 and (tmp_path / "c.png").read_bytes()[:4] == b"\x89PNG"


FAILING_PLUGIN = """
import sys
from custom_optimizer import RandomSearch
from optimizers import registry
from optimizers.common.cli import main


class FailingSearch(RandomSearch):
    description = "Fails in its constructor (for tests)."

    def __init__(self, *args, **kwargs):
        raise RuntimeError("broken on purpose")


registry.register("failing_search")(FailingSearch)
sys.exit(main(sys.argv[1:]))
"""


def test_run_and_compare_fail_a_plugin_alike(tmp_path):
    """``run`` and ``compare`` both write failed.txt and print the same line, for an exception
    from the plugin's constructor too; the other runs of a comparison go on."""
    common = ["--budget", "16", "--episode-seconds", "2", "--env-kw", "start_time=0.5", "--evaluator", "serial", "--no-progress"]
    out = subprocess.run([sys.executable, "-c", FAILING_PLUGIN, "run", "failing_search", *common,
                          "--out", str(tmp_path / "run")], capture_output=True, text=True)
    assert out.returncode == 1
    line = "failing_search: the constructor raised RuntimeError: broken on purpose"
    assert out.stderr.strip().splitlines() == [f"run run failed: {line} (traceback in {tmp_path / 'run' / 'failed.txt'})"]
    assert "Traceback" in (tmp_path / "run" / "failed.txt").read_text()
    assert json.loads((tmp_path / "run" / "result.json").read_text())["error"] == line
    out = subprocess.run([sys.executable, "-c", FAILING_PLUGIN, "compare", "random_search", "failing_search",
                          "--seeds", "1", *common, "--option", "random_search.batch_size=4", "--suite-episodes", "1",
                          "--out", str(tmp_path / "cmp")], capture_output=True, text=True)
    assert out.returncode == 1, out.stderr
    assert f"run failing_search-seed0 failed: {line}" in out.stderr
    assert "1 run(s) failed: failing_search-seed0" in out.stderr
    assert "| random_search |" in out.stdout
    assert (tmp_path / "cmp" / "failing_search-seed0" / "failed.txt").exists()


def test_describe_shows_presets_and_every_field_with_its_docstring():
    out = cli("describe", "ga")
    assert out.returncode == 0, out.stderr
    assert "integral" in out.stdout and "[fitness distance]" in out.stdout
    assert "  weight_sigma: float = 0.2\n      Standard deviation of a weight change" in out.stdout
    from optimizers.oscillator_ga import GAConfig
    import dataclasses
    for f in dataclasses.fields(GAConfig):
        assert f"  {f.name}: " in out.stdout


def test_compare_refuses_a_budget_too_small_before_any_run(tmp_path):
    out = cli("compare", "random_search", "ga", "--budget", "100", "--seeds", "1", "--out", str(tmp_path),
              "--option", "random_search.batch_size=4", "--no-progress")
    assert out.returncode == 2
    assert out.stderr.strip() == ("humanoid-crawl: error: run ga-seed0: budget 100 sim s is too small for its first "
                                  "generation (2000 sim s); the smallest budget that fits is 2000 sim s")
    assert not list(tmp_path.iterdir())


def test_installed_console_script_exists():
    assert shutil.which("humanoid-crawl", path=str(EXAMPLES.parent / ".venv" / "bin")) or \
        shutil.which("humanoid-crawl")


def test_plot_warns_in_one_line_when_its_runs_are_of_different_problems(tmp_path):
    """Curves of different problems share no fitness axis: `plot` says so, naming what differs
    (here the paper's Fig. 4, distance, against Fig. 7, efficiency), and still draws them; runs
    of one problem plot without a word."""
    figures = ROOT / "experiments/paper-figures/runs-paper"
    mixed = cli("plot", str(figures / "fig4/ga-distance-seed0"), str(figures / "fig7/ga-integral-seed0"),
                "--out", str(tmp_path / "mixed.png"))
    assert mixed.returncode == 0 and (tmp_path / "mixed.png").is_file()
    assert mixed.stderr.splitlines() == [
        "humanoid-crawl: warning: these runs are of 2 different problems, so their fitness axes differ: "
        f"{figures / 'fig4/ga-distance-seed0'} and {figures / 'fig7/ga-integral-seed0'} differ in fitness"]
    same = cli("plot", str(figures / "fig7/ga-integral-seed0"), str(figures / "fig7/ga-annealed-seed0"),
               "--out", str(tmp_path / "same.png"))
    assert same.returncode == 0 and same.stderr == ""
