"""The tuning rule (humanoid-crawl sweep): a small, charged grid of one optimiser's options,
on seeds apart from the comparison's, the best setting chosen by its median final fitness."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from optimizers import Budget, Problem
from optimizers.common.running.sweep import SWEEP_SEED_BASE, grid_settings, next_value, sweep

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
                           "--grid", "max_amplitude=[1.0,0.3]", "--extend", "max_amplitude=[0.2,1.0]",
                           "--option", "batch_size=4", "--seeds", "1",
                           "--budget", "8", "--episode-seconds", "2", "--env-kw", "start_time=0.5",
                           "--evaluator", "serial", "--out", str(out), "--no-progress"],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "setting(s) x 1 seed(s) (100)" in done.stdout
    assert "extended past a chosen edge value within its bounds (max_amplitude 0.2 to 1)" in done.stdout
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
    out = subprocess.run([sys.executable, "-m", "optimizers.common.running.sweep", *map(str, files)], capture_output=True,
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
        out = subprocess.run([sys.executable, "-m", "optimizers.common.running.sweep", *map(str, args)], capture_output=True,
                             text=True)
        assert out.returncode == 2 and message in out.stderr and "Traceback" not in out.stderr, out.stderr


@pytest.mark.parametrize("values, chosen, bounds, expected", [
    ([0.2, 0.1, 0.4], 0.4, (0.025, 1.6), (0.8, "edge")),
    ([0.2, 0.1, 0.4], 0.1, (0.025, 1.6), (0.05, "edge")),
    ([0.2, 0.1, 0.4], 0.2, (0.025, 1.6), (None, "interior")),
    ([0.2, 0.1, 0.4, 0.8, 1.6], 1.6, (0.025, 1.6), (None, "bound")),
    ([18, 9, 36], 9, (4, 144), (4, "edge")),
    ([18, 9, 36, 4], 4, (4, 144), (None, "bound")),
])
def test_an_edge_choice_extends_by_halving_or_doubling_within_its_bounds(values, chosen, bounds, expected):
    assert next_value(values, chosen, bounds) == expected


@pytest.mark.parametrize("grid, extend, message", [
    ({"weight_sigma": [0.2, 0.4]}, {"sigma0": [0.1, 1.0]}, "not in the grid"),
    ({"weight_sigma": [0.2]}, {"weight_sigma": [0.1, 1.0]}, "2 or more positive numbers"),
    ({"weight_sigma": [0.2, 0.4]}, {"weight_sigma": [0.3, 1.0]}, "outside its bounds"),
    ({"weight_sigma": [0.2, 0.4]}, {"weight_sigma": 1.0}, "needs its bounds"),
])
def test_bad_extensions_are_refused_before_anything_runs(tmp_path, grid, extend, message):
    with pytest.raises(ValueError, match=message):
        sweep("ga", grid, TINY, Budget(8.0), 1, tmp_path / "s", extend=extend, evaluator="serial")
    assert not (tmp_path / "s").exists()


SMALL_GA = {"population_size": 4, "survivors": 2, "offspring_per_survivor": 1}


@pytest.mark.slow
def test_an_extended_sweep_goes_past_an_edge_choice_until_it_is_interior_or_at_its_bound(tmp_path):
    """Without annealing the GA never reads its temperature: every setting ties, the default is
    kept, and a default at the grid's low edge is bracketed by one halving (2.0 in 1.0 .. 4.0),
    or stops at its bound. Resumed, the sweep reuses every run and takes the same steps."""
    result = sweep("ga", {"initial_temperature": [2.0, 4.0]}, TINY, Budget(8.0), 1, tmp_path / "free",
                   base_options=SMALL_GA, extend={"initial_temperature": (0.5, 16.0)}, evaluator="serial")
    assert result.settings == [{"initial_temperature": v} for v in (2.0, 4.0, 1.0)]
    assert result.chosen == 0 and result.passes[0]["stopped"] == {"initial_temperature": "interior"}
    assert result.sim_seconds == 3 * 8.0  # the extension's run charged like the grid's
    assert "initial_temperature = 2 (interior" in (tmp_path / "free" / "sweep.md").read_text()
    stamp = (tmp_path / "free" / "02-initial_temperature=1.0" / "ga-seed100" / "result.json").stat().st_mtime_ns
    again = sweep("ga", {"initial_temperature": [2.0, 4.0]}, TINY, Budget(8.0), 1, tmp_path / "free",
                  base_options=SMALL_GA, extend={"initial_temperature": (0.5, 16.0)}, evaluator="serial")
    assert again.settings == result.settings and again.chosen == 0
    assert (tmp_path / "free" / "02-initial_temperature=1.0" / "ga-seed100" / "result.json").stat().st_mtime_ns == stamp
    bounded = sweep("ga", {"initial_temperature": [2.0, 4.0]}, TINY, Budget(8.0), 1, tmp_path / "bound",
                    base_options=SMALL_GA, extend={"initial_temperature": (2.0, 16.0)}, evaluator="serial")
    assert len(bounded.settings) == 2 and bounded.passes[0]["stopped"] == {"initial_temperature": "bound"}


@pytest.mark.slow
def test_a_coordinate_sweep_tunes_one_knob_at_a_time_from_the_last_choice(tmp_path):
    """The second knob's pass starts from the first's choice (not run again) with the second at
    its default; its other values run with the first knob at its choice."""
    result = sweep("ga", {"initial_temperature": [2.0, 4.0], "temperature_decay": [0.98, 0.49]}, TINY, Budget(8.0),
                   1, tmp_path, base_options=SMALL_GA, extend={"initial_temperature": (0.5, 16.0)},
                   coordinate=True, evaluator="serial")
    assert result.settings == [{"initial_temperature": 2.0}, {"initial_temperature": 4.0},
                               {"initial_temperature": 1.0}, {"initial_temperature": 2.0, "temperature_decay": 0.49}]
    assert [p["settings"] for p in result.passes] == [[0, 1, 2], [0, 3]]
    assert result.chosen_options == {"initial_temperature": 2.0}  # every tie keeps the default
    doc = json.loads((tmp_path / "sweep.json").read_text())
    assert doc["mode"] == "coordinate" and doc["sim_seconds_total"] == 4 * 8.0


def test_the_fairness_rules_sweeps_are_valid_and_name_their_reasons():
    """Each method's two knobs (docs/fairness.md): grids with the default first inside their bounds,
    every setting a valid run of each campaign's sweep budget; every RL agent's second knob is its
    reward's energy weight; paper-budget-v2 tunes exactly its three methods."""
    from optimizers.common.running.fairness import CAMPAIGNS, RULE
    from optimizers.common.running.runner import RunSpec, parse_entry, plan
    from optimizers.common.running.sweep import check_extension

    assert set(RULE) == {"ga:integral", "cma", "ppo", "sac"}
    assert CAMPAIGNS["paper-budget-v2"].methods == ("ga:integral", "cma", "ppo")
    assert CAMPAIGNS["sample-efficiency"].methods == ("ga:integral", "cma", "ppo", "sac")
    for rl in ("ppo", "sac"):
        assert RULE[rl].knobs[1].name == "reward_energy_weight"
    for campaign in CAMPAIGNS.values():
        for entry in campaign.methods:
            tuning = RULE[entry]
            grid = {k.name: list(k.grid) for k in tuning.knobs}
            check_extension(grid, {k.name: k.bounds for k in tuning.knobs})
            name, preset = parse_entry(entry)
            for k in tuning.knobs:
                assert k.why and k.bounds_why
                for v in (*k.grid, *k.bounds):
                    plan(RunSpec(name, Problem(), Budget.parse(campaign.sweep_budget), SWEEP_SEED_BASE, preset,
                                 {k.name: v}))


def test_a_campaign_refuses_a_method_the_rule_does_not_tune():
    from optimizers.common.running.fairness import CAMPAIGNS, Campaign

    with pytest.raises(ValueError, match="no rule for ga:annealed; methods with one: ga:integral, cma, ppo, sac"):
        Campaign("experiments/x", ("ga:annealed", "cma"), "quick", "quick", "why")
    with pytest.raises(ValueError, match="tunes ga:integral, cma, ppo; got 'sac'"):
        CAMPAIGNS["paper-budget-v2"].sweep_args("sac")


def _markdown_rows(text: str, first_cell: str) -> list[list[str]]:
    """The rows of the table whose header's first cell is ``first_cell``, as stripped cells."""
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"| {first_cell} |"))
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip().strip("|").split("|")])
    return rows


def test_the_rule_in_the_docs_the_campaign_and_the_code_agree():
    """docs/fairness.md's tables, each campaign's runner and README commands are the rule the code
    holds (optimizers/common/running/fairness.py): the same knobs in the same order, grids and
    bounds; the same methods a campaign, at the same budgets; and no campaign sweeps a method it
    does not name."""
    import shlex
    from pathlib import Path

    from optimizers.common.running.fairness import CAMPAIGNS, RULE, SWEEP_SEEDS

    root = Path(__file__).resolve().parents[1]
    doc = (root / "docs/fairness.md").read_text().split("\n## The first edition")[0]  # not the first edition's
    documented = [(m.strip("`"), k.strip("`"), [float(v) for v in grid.split(",")],
                   tuple(float(b) for b in bounds.split(" to ")))
                  for m, k, grid, bounds, *_ in _markdown_rows(doc, "method")]
    assert documented == [(t.entry, k.name, [float(v) for v in k.grid], tuple(float(b) for b in k.bounds))
                          for t in RULE.values() for k in t.knobs]

    def seconds(cell: str) -> float:
        return Budget.parse(cell.split(" (")[0].replace(",", "")).sim_seconds

    campaigns = {name.strip("`"): (tuple(m.strip("`") for m in methods.split(", ")), seconds(sweep), seconds(budget),
                                   why.replace("`", ""))
                 for name, methods, sweep, budget, why in _markdown_rows(doc, "campaign")}
    assert campaigns == {name: (c.methods, Budget.parse(c.sweep_budget).sim_seconds, Budget.parse(c.budget).sim_seconds,
                                c.sweep_budget_why) for name, c in CAMPAIGNS.items()}
    for campaign in CAMPAIGNS.values():
        runner = (root / campaign.folder / "run.sh").read_text()
        readme = (root / campaign.folder / "README.md").read_text().replace(" \\\n      ", " ")
        for entry in campaign.methods:
            args = shlex.join(campaign.sweep_args(entry))
            assert f'"${{HC[@]}}" {args} ' in runner
            assert f"humanoid-crawl {args}\n" in readme
        for entry in set(RULE) - set(campaign.methods):
            assert f" sweep {entry} " not in runner and f"sweep-{entry.split(':')[0]}" not in runner
        compare = shlex.join(campaign.compare_args())
        assert compare in runner and compare in readme and f"--seeds {SWEEP_SEEDS} " in runner
