"""The tuning rule (humanoid-crawl sweep): a small, charged grid of one optimiser's options,
on seeds apart from the comparison's, the best setting chosen by its median final fitness."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from optimizers import Budget, Problem
from optimizers.common.sweep import SWEEP_SEED_BASE, grid_settings, sweep

TINY = Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5})


@pytest.mark.slow
def test_a_sweep_runs_every_setting_charges_it_and_chooses_by_the_median(tmp_path):
    result = sweep("random_search", {"max_amplitude": [1.0, 0.2, 0.5]}, TINY, Budget(8.0), 2, tmp_path,
                   base_options={"batch_size": 4}, evaluator="serial")
    doc = json.loads((tmp_path / "sweep.json").read_text())
    assert [r["setting"] for r in doc["settings"]] == [{"max_amplitude": a} for a in (1.0, 0.2, 0.5)]
    medians = []
    for row in doc["settings"]:
        finals = []
        for seed in (SWEEP_SEED_BASE, SWEEP_SEED_BASE + 1):  # never the comparison's seeds 0, 1, ...
            run_dir = tmp_path / row["folder"] / f"random_search-seed{seed}"
            spec = json.loads((run_dir / "run.json").read_text())
            assert spec["config"]["max_amplitude"] == row["setting"]["max_amplitude"] and spec["config"]["batch_size"] == 4
            finals.append(json.loads((run_dir / "final.json").read_text())["fitness"])
        assert row["fitness_median"] == pytest.approx(float(np.median(finals)))
        medians.append(row["fitness_median"])
        assert row["sim_seconds"] == 2 * 8.0  # two runs, each its whole budget, all charged
    assert doc["chosen"] == int(np.argmax(medians)) == result.chosen
    assert doc["sim_seconds_total"] == 3 * 2 * 8.0
    assert result.chosen_options == doc["settings"][doc["chosen"]]["setting"]
    table = (tmp_path / "sweep.md").read_text()
    assert f'[options."random_search"]' in table and f"max_amplitude = {result.chosen_options['max_amplitude']}" in table
    # a rerun reuses every finished run
    stamp = (tmp_path / doc["settings"][0]["folder"] / f"random_search-seed{SWEEP_SEED_BASE}" / "result.json").stat().st_mtime_ns
    again = sweep("random_search", {"max_amplitude": [1.0, 0.2, 0.5]}, TINY, Budget(8.0), 2, tmp_path,
                  base_options={"batch_size": 4}, evaluator="serial")
    assert again.chosen == result.chosen
    assert (tmp_path / doc["settings"][0]["folder"] / f"random_search-seed{SWEEP_SEED_BASE}"
            / "result.json").stat().st_mtime_ns == stamp


@pytest.mark.slow
def test_a_tie_keeps_the_setting_listed_first(tmp_path):
    """Without annealing the GA never reads anneal_to_budget: both settings run the very same
    search, and the one listed first is kept, whichever it is."""
    small = {"population_size": 4, "survivors": 2, "offspring_per_survivor": 1}
    for order in ([False, True], [True, False]):
        result = sweep("ga", {"anneal_to_budget": order}, TINY, Budget(8.0), 1, tmp_path / str(order[0]),
                       base_options=small, evaluator="serial")
        a, b = (r["fitness_median"] for r in result.rows)
        assert a == b and result.chosen == 0 and result.chosen_options == {"anneal_to_budget": order[0]}


@pytest.mark.parametrize("grid, message", [
    ({}, "at least one option"),
    ({"max_amplitude": 0.5}, "needs a list of values"),
    ({"max_amplitude": [0.5, 0.5]}, "lists a value twice"),
])
def test_bad_grids_are_refused(grid, message):
    with pytest.raises(ValueError, match=message):
        grid_settings(grid)


def test_an_unknown_option_is_refused_before_anything_runs(tmp_path):
    with pytest.raises(ValueError, match="unknown"):
        sweep("random_search", {"max_amplitude": [0.5], "no_such_field": [1, 2]}, TINY, Budget(8.0), 1,
              tmp_path / "sweep", evaluator="serial")
    assert not (tmp_path / "sweep").exists()


def test_sweep_command(tmp_path):
    out = tmp_path / "sweep"
    done = subprocess.run([sys.executable, "-m", "optimizers.common.cli", "sweep", "random_search",
                           "--grid", "max_amplitude=[1.0,0.3]", "--option", "batch_size=4", "--seeds", "1",
                           "--budget", "8", "--episode-seconds", "2", "--env-kw", "start_time=0.5",
                           "--evaluator", "serial", "--out", str(out), "--no-progress"],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "Sweep of random_search: 2 setting(s) x 1 seed(s) (100)" in done.stdout
    assert (out / "00-max_amplitude=1.0" / "report.html").exists() and (out / "01-max_amplitude=0.3").is_dir()


def _sweep_json(path, entry, chosen, base=None):
    path.mkdir(parents=True)
    doc = {"entry": entry, "base_options": base or {}, "chosen": None if chosen is None else 1,
           "chosen_options": chosen}
    (path / "sweep.json").write_text(json.dumps(doc))
    return path / "sweep.json"


def test_the_chosen_settings_become_compares_toml(tmp_path):
    import tomllib

    files = [_sweep_json(tmp_path / "ga", "ga:integral", {"weight_sigma": 0.1}),
             _sweep_json(tmp_path / "cma", "cma", {"sigma0": 0.6}, base={"population_size": 18}),
             _sweep_json(tmp_path / "ppo", "ppo", {"learning_rate": 0.0005})]
    out = subprocess.run([sys.executable, "-m", "optimizers.common.sweep", *map(str, files)], capture_output=True,
                         text=True)
    assert out.returncode == 0, out.stderr
    assert tomllib.loads(out.stdout) == {"options": {"ga:integral": {"weight_sigma": 0.1},
                                                     "cma": {"population_size": 18, "sigma0": 0.6},
                                                     "ppo": {"learning_rate": 0.0005}}}
    # compare --config reads the tables entry by entry: a bad value there is refused by its name
    (tmp_path / "tuned.toml").write_text(out.stdout.replace("sigma0 = 0.6", "sigma0 = -1"))
    cli = subprocess.run([sys.executable, "-m", "optimizers.common.cli", "compare", "ga:integral", "cma", "ppo",
                          "--config", str(tmp_path / "tuned.toml"), "--budget", "smoke", "--out", str(tmp_path / "c")],
                         capture_output=True, text=True)
    assert cli.returncode == 2 and "sigma0" in cli.stderr and "-1" in cli.stderr, cli.stderr
    assert not (tmp_path / "c").exists()
    nothing = _sweep_json(tmp_path / "none", "cma", None)
    untyped = _sweep_json(tmp_path / "null", "cma", {"sigma0": 0.6}, base={"population_size": None})
    for args, message in (([files[1], nothing], "chose nothing"), ([files[1], files[1]], "a second sweep of cma"),
                          ([tmp_path / "missing.json"], "not a sweep.json"),
                          ([untyped], "population_size=None of cma has no TOML form; give it on the command line "
                                      "(--option cma.population_size=null)")):
        out = subprocess.run([sys.executable, "-m", "optimizers.common.sweep", *map(str, args)], capture_output=True,
                             text=True)
        assert out.returncode == 2 and message in out.stderr and "Traceback" not in out.stderr, out.stderr
