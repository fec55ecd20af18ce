"""The gait library (issue 48, item 2): evolved per command, later gaits from earlier gaits' states,
measured per cycle in the body's frame, one plain versioned JSON file."""

from __future__ import annotations

import json
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

from humanoid_crawl_env import ENV_ID
from optimizers.common import Budget
from optimizers.library import (LeadIn, LibrarySettings, evolve_library, load_library, measure_cycles,
                                save_library)
from optimizers.common.trials.scenarios import MAX_RUN_SEED
from optimizers.library.checkpoint import LibraryCheckpoint
from optimizers.library.evolution import GA_DEFAULTS, gait_seed

TINY = {"population_size": 4, "survivors": 2, "offspring_per_survivor": 1}
"""A GA of 4: one generation of each gait fits the tiny budgets below."""


def _tiny(**kwargs) -> LibrarySettings:
    return LibrarySettings(**{"commands": ("forwards", "turn_left"), "options": TINY, "budget": Budget(30.0),
                              "gait_cycles": 2, "lead_cycles": 1, "measure_cycles": 2, "switch_cycles": 1, **kwargs})


@pytest.fixture(scope="module")
def library():
    return evolve_library(_tiny())


def test_later_gaits_are_evolved_from_the_states_earlier_gaits_produce(library):
    assert library.commands == ["forwards", "turn_left"]
    assert library.gait("forwards").evolved_from == ["standing"]
    assert library.gait("turn_left").evolved_from == ["forwards"]
    times = np.linspace(0, 3, 31)
    for gait in library.gaits:  # every gait shares the 1 Hz cycle
        np.testing.assert_allclose(gait.controller.actions(times), gait.controller.actions(times + 1.0), atol=1e-9)
    for gait in library.gaits:
        assert gait.budget_sim_seconds > 0 and len(gait.cycles) == 2
    assert [g.measured_after for g in library.gaits] == ["standing", "forwards"]  # in the motion it was evolved for
    pair = [(s["from"], s["to"]) for s in library.switching]
    assert pair == [("forwards", "turn_left"), ("turn_left", "forwards")]
    assert library.budget_sim_seconds["evolution"] == sum(g.budget_sim_seconds for g in library.gaits)


def test_the_same_seed_evolves_the_same_library_and_it_survives_its_file(library, tmp_path):
    again = evolve_library(_tiny())
    assert again.to_dict() == library.to_dict()
    save_library(library, tmp_path / "library.json")
    doc = json.loads((tmp_path / "library.json").read_text())
    assert doc["format"] == "humanoid-crawl gait library" and doc["format_version"] == 2
    assert doc["body"]["actuation"] == "torque" and doc["body"]["joint_strength"] == [50.0] * 20  # §2.1's motors
    assert load_library(tmp_path / "library.json").to_dict() == library.to_dict()


def test_no_two_gaits_of_a_campaigns_libraries_share_their_optimisers_seed():
    """Libraries of seeds 0 to 4 (a verdict's five), four gaits each: twenty distinct seeds, so
    that no gait starts from the population of another library's gait (seed + index did: library
    1's first gait was library 0's second gait's start) and the libraries are independent samples."""
    seeds = [gait_seed(seed, i) for seed in range(5) for i in range(4)]
    assert len(set(seeds)) == len(seeds)
    assert all(0 <= s <= MAX_RUN_SEED for s in seeds)  # training seeds, below every held-out range
    assert seeds == [gait_seed(seed, i) for seed in range(5) for i in range(4)]  # and the same every time


def test_a_lead_in_plays_the_lead_then_the_gait_on_one_clock(library):
    lead, gait = library.gait("forwards").controller, library.gait("turn_left").controller
    times = np.arange(240) / 60
    played = LeadIn(lead, 2.0, gait).actions(times)
    np.testing.assert_array_equal(played[:120], lead.actions(times[:120]))
    np.testing.assert_array_equal(played[120:], gait.actions(times[120:]))


def test_cycles_are_measured_in_the_body_frame_at_each_cycles_start(library):
    """One cycle from 3 s equals the directed measures of a trial whose start time is 3 s."""
    gait = library.gait("forwards").controller
    cycles, diverged = measure_cycles(gait, 3.0, 2)
    info = info_at(gait, 3.0, 5.0)
    assert not diverged and len(cycles) == 2
    assert cycles[0].forward == pytest.approx(info_at(gait, 3.0, 4.0)["body_forward"], abs=1e-9)
    assert cycles[0].left == pytest.approx(info_at(gait, 3.0, 4.0)["body_left"], abs=1e-9)
    assert cycles[0].yaw + cycles[1].yaw == pytest.approx(info["yaw_change"], abs=1e-9)


def info_at(controller, start, end):
    env = gym.make(ENV_ID, start_time=start).unwrapped
    env.reset(seed=0)
    _, info = env.play(controller.actions(np.arange(int(end * 60)) / 60))
    env.close()
    return info


def _write(tmp_path, doc):
    path = tmp_path / "library.json"
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return path


@pytest.mark.parametrize("change, message", [
    (lambda d: d.update(gaits=[]), "the library holds no gaits"),
    (lambda d: d.update(format_version=7), "format_version 7; this version reads 1, 2"),
    (lambda d: d["body"]["joint_strength"].__setitem__(3, 10.0), r"was evolved on another body than its env_kwargs "
                                                                 r"build here: joint_strength differs at 1 of 20"),
    (lambda d: d.pop("body"), r"\"body\" must be an object .*format_version 2"),
    (lambda d: d.pop("format"), "not a gait library"),
    (lambda d: d["gaits"][0].update(kind="ppo_policy"), "controller kind must be one of oscillator_graph"),
    (lambda d: d["gaits"][0]["controller"]["edges"][0].update(target="left_tail"), "malformed oscillator_graph"),
    (lambda d: d["gaits"][1].update(command="forwards"), "two gaits for one command"),
    (lambda d: d["gaits"][0].update(command="jump"), "command must be one of forwards"),
    (lambda d: d["gaits"][0].update(cycles=[{"forward": "far"}]), "\"cycles\" must be a list"),
    (lambda d: d["env_kwargs"].update(engine="mujoco", actuation="muscle"), "drives the 20 torque motors"),
])
def test_a_bad_library_is_one_clear_line(library, tmp_path, change, message):
    doc = json.loads(json.dumps(library.to_dict()))
    change(doc)
    with pytest.raises(ValueError, match=message) as caught:
        load_library(_write(tmp_path, doc))
    assert "\n" not in str(caught.value)


def test_a_library_written_before_the_body_was_recorded_still_loads(library, tmp_path):
    doc = json.loads(json.dumps(library.to_dict()))
    doc["format_version"] = 1
    doc.pop("body")
    loaded = load_library(_write(tmp_path, doc))
    assert loaded.body == library.body and loaded.to_dict() == library.to_dict()


def test_an_unreadable_library_file_is_one_clear_line(tmp_path):
    with pytest.raises(ValueError, match="gait library not found"):
        load_library(tmp_path / "none.json")
    with pytest.raises(ValueError, match="library"):
        load_library(_write(tmp_path, "{not json"))


def test_an_optimiser_whose_gaits_do_not_share_the_cycle_is_refused():
    with pytest.raises(ValueError, match="do not repeat every 1 s: give it integral frequencies"):
        evolve_library(_tiny(options={**TINY, "integral_frequencies": False}))
    assert GA_DEFAULTS["integral_frequencies"]


def test_an_interrupted_library_evolution_resumes_to_the_very_same_library(tmp_path):
    settings = _tiny(budget=Budget(40.0))  # four generations of the first gait, three of the second
    whole = evolve_library(settings)
    path, lines = tmp_path / "lib.checkpoint.pkl", []

    def stop_at(n):
        def progress(line):
            lines.append(line)
            if len(lines) == n:
                raise KeyboardInterrupt
        return progress

    for n in (2, 6):  # after the first gait's second generation; after the second gait's first
        with pytest.raises(KeyboardInterrupt):
            evolve_library(settings, stop_at(n), LibraryCheckpoint.open(path, settings))
    assert lines[2].startswith(f"resuming from {path}: 0 gait(s) done, at generation 2 of forwards")
    with pytest.raises(ValueError, match="is of another library .* delete it to start this one anew"):
        LibraryCheckpoint.open(path, _tiny(budget=Budget(40.0), seed=1))
    resumed = LibraryCheckpoint.open(path, settings)
    assert len(resumed.gaits) == 1 and resumed.search.optimizer.generation == 1
    assert [s["from_gait"] for s in resumed.sessions] == [0, 0, 1]
    assert evolve_library(settings, checkpoint=resumed).to_dict() == whole.to_dict()
    same = _tiny(budget=Budget(40), options={**TINY, "annealing": True, "weight_sigma": 0.2})  # the defaults, said
    assert LibraryCheckpoint.open(path, same).resumed


def test_library_evolve_and_show_from_the_command_line(tmp_path):
    cli = [sys.executable, "-m", "optimizers.common.cli", "library"]
    written = tmp_path / "new" / "folder" / "lib.json"  # as the docs' /tmp/courses-smoke/library.json: made for it
    out = subprocess.run(cli + ["evolve", "--out", str(written), "--budget", "20", "--commands",
                                "backwards,turn_right", *[f"--option={k}={v}" for k, v in TINY.items()]],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert [f.name for f in written.parent.iterdir()] == ["lib.json"]  # no temporary file left beside it
    shown = subprocess.run(cli + ["show", str(written)], capture_output=True, text=True)
    assert shown.returncode == 0 and "turn_right" in shown.stdout and "backwards -> turn_right" in shown.stdout
    foreign = tmp_path / "x.checkpoint.pkl"  # a checkpoint someone sent: a pickle, never loaded unsigned
    foreign.write_bytes(b"not a signed checkpoint")
    sent = subprocess.run(cli + ["evolve", "--out", str(tmp_path / "x.json"), "--budget", "20"],
                          capture_output=True, text=True)
    assert sent.returncode == 2 and sent.stderr.count("\n") == 1 and "is not signed, so it is not loaded" in sent.stderr
    assert foreign.read_bytes() == b"not a signed checkpoint" and not (tmp_path / "x.json").exists()
    bad = subprocess.run(cli + ["evolve", "--out", str(tmp_path / "x.json"), "--commands", "forwards,fly"],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "commands must be distinct, from" in bad.stderr
    (tmp_path / "file").write_text("")
    blocked = subprocess.run(cli + ["evolve", "--out", str(tmp_path / "file" / "lib.json"), "--budget", "20"],
                             capture_output=True, text=True)  # refused before any trial, not after the evolution
    assert blocked.returncode == 2 and blocked.stderr.count("\n") == 1, blocked.stderr
    assert "its folder cannot be made" in blocked.stderr and "generation" not in blocked.stderr


def test_a_library_evolves_measures_and_follows_a_course_on_mujoco_too():
    pytest.importorskip("mujoco")
    from optimizers.library.following import follow_course

    library = evolve_library(_tiny(env_kwargs={"engine": "mujoco"}))
    assert library.env_kwargs == {"engine": "mujoco"} and all(len(g.cycles) == 2 for g in library.gaits)
    result = follow_course(library, seed=0, seconds=4.0)
    assert result.gaits[0] == (0.0, "forwards") and not result.diverged


def test_a_library_for_the_muscle_body_is_refused_in_one_line_before_any_trial(library):
    from optimizers.library.following import follow_course

    muscles = {"engine": "mujoco", "actuation": "muscle"}
    with pytest.raises(ValueError, match="drives the 20 torque motors; actuation='muscle' is not supported") as caught:
        _tiny(env_kwargs=muscles)
    assert "\n" not in str(caught.value)
    with pytest.raises(ValueError, match="drives the 20 torque motors"):
        follow_course(library, seed=0, env_kwargs=muscles)


def test_the_process_pool_evolves_the_library_the_serial_evaluator_does(library):
    assert evolve_library(_tiny(evaluator="process", workers=2)).to_dict() == library.to_dict()


def test_library_options_read_as_the_other_commands_read_them(capsys):
    from optimizers.common.cli import build_parser

    parser = build_parser()
    words = ["--option", "population_size=4", "--option", "selection=tournament", "--env-kw", "terrain=rough"]
    evolve = parser.parse_args(["library", "evolve", "--out", "lib.json", *words[:4], *words[4:]])
    run = parser.parse_args(["run", "ga", *words])
    assert evolve.option == run.option == [("population_size", 4), ("selection", "tournament")]
    assert evolve.env_kw == run.env_kw == [("terrain", "rough")]
    with pytest.raises(SystemExit):
        parser.parse_args(["library", "follow", "lib.json", "--env-kw", "=rough"])
    assert "expected KEY=VALUE, got '=rough'" in capsys.readouterr().err
