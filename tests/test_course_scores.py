"""Scoring a controller on the held-out course suite (issue 48, item 5), and the GIF of a course.

Small: one suite course, a few seconds of it, in both engines; a tiny library and a tiny PPO
run trained on the navigation env."""

from __future__ import annotations

import json

import numpy as np
import pytest

from humanoid_crawl_env import NAVIGATE_ENV_ID
from humanoid_crawl_env.course_suite import COURSE_SUITE_SEED_BASE, suite_course
from humanoid_crawl_env.render_markers import TARGET_RGB
from optimizers.common import Budget, Problem, save_controller
from optimizers.common.cli import main
from optimizers.common.running import runner as harness
from optimizers.library import LibrarySettings, evolve_library, save_library
from optimizers.library.course_scores import ENGINES, read_scores, score_controller, write_scores
from optimizers.library.following import follow_course

TINY_GA = {"population_size": 4, "survivors": 2, "offspring_per_survivor": 1}
TINY_PPO = {"n_envs": 1, "n_steps": 16, "batch_size": 16, "n_epochs": 1, "n_evaluations": 1}
SECONDS = 3.0
"""s of each suite course played: enough for the steering rule's first choice (at 2 s)."""


@pytest.fixture(scope="module")
def library():
    return evolve_library(LibrarySettings(commands=("forwards", "turn_left"), options=TINY_GA, budget=Budget(30.0),
                                          gait_cycles=2, lead_cycles=1, measure_cycles=2, switch_cycles=1))


@pytest.fixture(scope="module")
def library_file(library, tmp_path_factory):
    path = tmp_path_factory.mktemp("library") / "library.json"
    save_library(library, path)
    return path


@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory):
    problem = Problem(env_id=NAVIGATE_ENV_ID, episode_seconds=3.0, env_kwargs={"start_time": 0.5},
                      fitness="course_progress")
    run_dir = tmp_path_factory.mktemp("ppo") / "ppo-nav"
    harness.run("ppo", problem, Budget(8.0), seed=0, run_dir=run_dir, options=TINY_PPO, evaluator="serial")
    return run_dir


def _check_summary(part):
    [course] = part["courses"]
    assert course["seed"] == COURSE_SUITE_SEED_BASE and course["waypoints"] == 3
    s = part["summary"]
    assert s["courses"] == 1 and s["waypoints"] == 3 and s["share_reached"] == s["waypoints_reached"] / 3
    assert s["divergences"] == int(course["diverged"])
    assert s["median_path_ratio"] == course["path_ratio"]


def test_a_library_is_scored_in_both_engines_the_same_each_time_and_its_file_round_trips(library_file, tmp_path):
    doc = score_controller(library_file, ENGINES, size=1, seconds=SECONDS)
    assert doc["controller"]["kind"] == "library" and list(doc["engines"]) == ["pybullet", "mujoco"]
    assert doc["suite"]["name"] == "held-out-courses-v1" and doc["suite"]["courses"] == [suite_course(0).round(6).tolist()]
    for part in doc["engines"].values():
        _check_summary(part)
        assert part["courses"][0]["gaits"][0][1] == "forwards"  # the steering controller's own record
    assert score_controller(library_file, ENGINES, size=1, seconds=SECONDS) == doc  # same seed, same scores
    table = write_scores(doc, tmp_path / "scores.json")
    assert read_scores(tmp_path / "scores.json") == json.loads(json.dumps(doc))
    assert "| pybullet |" in table.read_text() and "| mujoco |" in table.read_text()


def test_a_ppo_run_trained_on_the_navigation_env_is_scored_from_its_folder(ppo_run):
    doc = score_controller(ppo_run, ENGINES, size=1, seconds=SECONDS)
    assert doc["controller"]["kind"] == "controller" and doc["controller"]["controller_kind"] == "sb3_ppo"
    assert doc["controller"]["problem"]["env_id"] == NAVIGATE_ENV_ID
    for part in doc["engines"].values():
        _check_summary(part)
    assert score_controller(ppo_run / "best.json", ("mujoco",), 1, SECONDS)["engines"]["mujoco"] == \
        doc["engines"]["mujoco"]


def _one_line_error(capsys, argv, match):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and match in err, err


def test_bad_input_is_one_line_naming_the_problem(library, library_file, tmp_path, capsys):
    crawl = tmp_path / "crawl" / "best.json"  # a controller made on the paper's env: it sees no target
    save_controller(crawl, library.gait("forwards").controller, Problem())
    _one_line_error(capsys, ["courses", str(crawl)], "not HumanoidCrawlNavigate-v0")
    _one_line_error(capsys, ["courses", str(tmp_path / "missing.json")], "not found")
    doc = json.loads(library_file.read_text())
    doc["body"]["joint_strength"] = [10.0] * 20  # a library for another body than its world builds
    (tmp_path / "other.json").write_text(json.dumps(doc))
    _one_line_error(capsys, ["courses", str(tmp_path / "other.json")], "another body")
    doc = json.loads(library_file.read_text())
    doc["env_kwargs"] = {"engine": "mujoco", "actuation": "muscle"}
    (tmp_path / "muscle.json").write_text(json.dumps(doc))
    _one_line_error(capsys, ["courses", str(tmp_path / "muscle.json")], "actuation='muscle' is not supported")
    _one_line_error(capsys, ["courses", str(library_file), "--courses", "0"], "--courses must be in 1..20")
    for steering in (["--rule", "bearing"], ["--blend"], ["--rule", "lookahead", "--horizon-cycles", "2"],
                     ["--horizon-cycles", "2"]):
        _one_line_error(capsys, ["courses", str(crawl.parent)] + steering, "steer a gait library only")
    _one_line_error(capsys, ["courses", str(library_file), "--horizon-cycles", "2"], "with rule 'lookahead'")
    _one_line_error(capsys, ["courses", str(library_file), "--seconds", "1"], "longer than the steering's start, 2 s")
    _one_line_error(capsys, ["courses", str(library_file), "--rule", "lookahead", "--horizon-cycles", "0"],
                    "horizon_cycles must be an integer in 1..6")
    _one_line_error(capsys, ["library", "follow", str(library_file), "--horizon-cycles", "2"],
                    "give it with --rule lookahead")
    (tmp_path / "scores.json").write_text(json.dumps({"format": "humanoid-crawl course scores", "format_version": 1,
                                                      "suite": {"name": "held-out-courses-v0", "size": 20}}))
    with pytest.raises(ValueError, match="another course suite"):
        read_scores(tmp_path / "scores.json")


def test_a_library_scored_under_another_rule_keeps_its_scores_apart(library_file, tmp_path, capsys):
    lib = tmp_path / "library.json"
    lib.write_bytes(library_file.read_bytes())
    quick = ["--engine", "pybullet", "--courses", "1", "--seconds", str(SECONDS)]
    assert main(["courses", str(lib)] + quick) == 0
    assert main(["courses", str(lib), "--rule", "lookahead", "--horizon-cycles", "2"] + quick) == 0
    bearing, ahead = read_scores(tmp_path / "library.courses.json"), read_scores(tmp_path / "library.courses-lookahead2.json")
    assert bearing["settings"] == {"seconds": SECONDS, "blend": False, "rule": "bearing", "horizon_cycles": None}
    assert ahead["settings"] == {"seconds": SECONDS, "blend": False, "rule": "lookahead", "horizon_cycles": 2}
    assert (tmp_path / "library.courses-lookahead2.md").is_file()
    capsys.readouterr()


@pytest.mark.parametrize("engine", ENGINES)
def test_a_course_followed_with_its_frames_scores_what_it_scores_without(library, engine):
    kwargs = {"engine": engine}
    plain = follow_course(library, 0, env_kwargs=kwargs, seconds=SECONDS, waypoints=suite_course(0))
    frames: list[np.ndarray] = []
    drawn = follow_course(library, 0, env_kwargs=kwargs, seconds=SECONDS, waypoints=suite_course(0),
                          frames=frames, frame_every=30)
    assert drawn == plain  # the markers are in the picture only
    assert len(frames) == 1 + int(SECONDS * 60) // 30 and frames[0].shape == (240, 320, 3)
    if engine == "pybullet":  # painted in its exact colour (MuJoCo lights its geoms)
        assert (frames[0] == TARGET_RGB).all(axis=2).any()


def test_library_follow_writes_a_gif_of_the_course_and_prints_what_it_prints_without(library_file, tmp_path, capsys):
    argv = ["library", "follow", str(library_file), "--env-kw", "max_episode_steps=120"]
    assert main(argv) == 0
    plain = capsys.readouterr().out
    gif = tmp_path / "course.gif"
    assert main(argv + ["--gif", str(gif), "--fps", "5"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(plain) and f"wrote {gif}" in out
    import imageio.v3 as iio

    assert iio.imread(gif, index=None).shape[:3] == (1 + 120 // 12, 240, 320)  # a frame every 12 steps, and the first
