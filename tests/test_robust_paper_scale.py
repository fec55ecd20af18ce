"""experiments/robust-paper-scale, its rule as code before its runs (its README, *The rule*): five
seeds at the flat runs' settings; a finished run counts in the rows whose measure it has (a run
without its MuJoCo suite yet in the PyBullet rows), a failed or missing one is named and its group
judged without it; the floor under question 3 and the moonshot; one gait for the moonshot and the
survivor page. On committed runs' files and on gaits stated here; nothing is simulated."""

from __future__ import annotations

import importlib.util
import json
import math
import re
import shutil
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CAMPAIGN = ROOT / "experiments" / "robust-paper-scale"


def _module(name: str):
    sys.path.insert(0, str(CAMPAIGN))
    spec = importlib.util.spec_from_file_location(name, CAMPAIGN / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # its dataclasses look their module up by name
    spec.loader.exec_module(module)
    return module


verdict = _module("verdict")


def test_every_group_runs_five_seeds_at_the_settings_of_the_flat_runs_it_is_judged_against():
    from optimizers.common.running.fairness import VERDICT_SEEDS

    tuned = tomllib.loads((ROOT / "experiments/paper-budget-v2/tuned.toml").read_text())["options"]
    for name, methods in (("robust.toml", ["ga:integral", "ga:sensory", "cma"]),
                          ("cross-engine.toml", ["ga:integral", "ga:sensory"])):
        config = tomllib.loads((CAMPAIGN / name).read_text())
        assert config["seeds"] == VERDICT_SEEDS and config["budget"] == "paper" and config["optimizers"] == methods
        assert config["options"]["ga:integral"] == tuned["ga:integral"]
        assert config["options"]["ga:sensory"] == tuned["ga:integral"]  # the sensor nodes the one difference
        if "cma" in methods:
            assert config["options"]["cma"] == tuned["cma"]
    assert verdict.SEEDS == tuple(range(VERDICT_SEEDS)) and verdict.FLAT == ROOT / "experiments/paper-budget-v2"
    assert "FLAT=${FLAT:-experiments/paper-budget-v2}" in (CAMPAIGN / "run.sh").read_text()


def _copy_runs(source: Path, dest: Path, names: list[str]) -> Path:
    dest.mkdir()
    shutil.copy(source / "comparison.json", dest)
    for name in names:
        shutil.copytree(source / name, dest / name, ignore=shutil.ignore_patterns("checkpoint*", "transfer.json"))
    return dest


def _rows(text: str) -> dict[str, str]:
    return {r.split(" | ")[0].strip("| "): r.rsplit(" | ", 1)[1].strip(" |")
            for r in text.splitlines() if r.startswith("| Q")}


def test_a_failed_run_or_one_without_its_mujoco_suite_leaves_its_group_judged_and_is_named(tmp_path):
    """Committed robust runs (experiments/quick-robust) against committed flat ones
    (experiments/paper-budget), none replayed in MuJoCo yet, one of them failed: the PyBullet rows
    are judged on the rest, the rows of both engines wait, and every run not in a row is named."""
    seeds = range(3)
    flat = _copy_runs(ROOT / "experiments/paper-budget", tmp_path / "flat",
                      [f"{m}-seed{s}" for m in ("ga-integral", "cma") for s in seeds])
    robust = _copy_runs(ROOT / "experiments/quick-robust", tmp_path / "robust",
                        [f"{m}-seed{s}" for m in ("ga-integral", "ga-sensory", "cma") for s in seeds])
    result = json.loads((robust / "cma-seed2" / "result.json").read_text())
    (robust / "cma-seed2" / "result.json").write_text(json.dumps({**result, "status": "failed", "error": "test"}))
    out = tmp_path / "verdict.md"
    assert verdict.main(["--flat", str(flat), "--flat-mujoco", str(tmp_path / "none"), "--robust", str(robust),
                         "--cross", str(tmp_path / "cross"), "--out", str(out)]) == 0
    text = out.read_text()
    rows = _rows(text)
    assert rows["Q1: robust ga:integral > flat ga:integral"].startswith("not separated")  # 3 against 3
    assert "robust cma: " in text and "(n=2)" in text.split("Q1: robust cma > flat cma", 1)[1].split("\n")[0]
    assert rows["Q2: robust ga:sensory > robust ga:integral"].startswith("not separated")
    assert all(rows[r].startswith("not judged") for r in rows if "cross-engine" in r)
    every_row, pybullet_only = (text.split(head, 1)[1].split("\n")[0] for head in
                                ("Runs left out of every row: ", "Runs in the PyBullet rows only: "))
    assert "robust/cma-seed2 (failed)" in every_row
    assert "flat/cma-seed3 (not there yet)" in every_row and "robust/ga-sensory-seed4 (not there yet)" in every_row
    assert "cross/ (not made yet" in every_row
    assert "robust/ga-integral-seed0 (no MuJoCo suite yet" in pybullet_only
    assert "flat/ga-integral-seed2 (no MuJoCo suite yet" in pybullet_only and "robust/cma-seed2" not in pybullet_only
    # the floor: a quarter of the flat ga:integral runs' median nominal fitness, named with its runs
    nominal = sorted(json.loads((flat / f"ga-integral-seed{s}" / "final.json").read_text())["suite"]["nominal"]
                     ["fitness"] for s in seeds)[1]
    assert f"**The floor**: {verdict.FLOOR_FRACTION * nominal:.4g} (0.25 x " in text and "runs, 3 of 5)" in text


def _gait(run: str, pybullet: float, mujoco: float, nominal: float) -> object:
    return verdict.Gait(run, {"pybullet": pybullet, "mujoco": mujoco}, {"pybullet": nominal, "mujoco": nominal},
                        pybullet)


def _groups(flat: list, robust: list, cross: list) -> dict:
    return {"flat": {"ga:integral": flat, "cma": []}, "robust": {"ga:integral": robust, "ga:sensory": [], "cma": []},
            "cross-engine": {"ga:integral": cross, "ga:sensory": []}}


FLAT_GAITS = [_gait(f"ga-integral-seed{s}", 0.002, 0.0008, n) for s, n in enumerate((0.0024, 0.0028, 0.0032))]
"""Flat gaits whose median nominal fitness is 0.0028: a floor of 0.0007."""


def test_a_gait_that_gets_nowhere_in_both_engines_keeps_nothing_under_the_floor():
    nowhere = _gait("ga-integral-seed0", 1.0e-5, 1.0e-5, 1.0e-5)  # retention 1.0, of nothing
    walker = _gait("ga-integral-seed1", 0.0020, 0.0017, 0.0025)  # 0.85 both ways, above the floor
    one_engine = _gait("ga-integral-seed2", 0.0020, 0.0005, 0.0025)  # below the floor in MuJoCo
    groups = _groups(FLAT_GAITS, [], [nowhere, walker, one_engine])
    floor, runs = verdict.floor_of(groups)
    assert math.isclose(floor, 0.25 * 0.0028) and runs == 3
    assert nowhere.both_ways == 1.0 and not nowhere.walks(floor) and nowhere.retention_above(floor) == 0.0
    assert walker.walks(floor) and walker.retention_above(floor) == walker.both_ways == 0.0017 / 0.0020
    assert not one_engine.walks(floor) and one_engine.retention_above(floor) == 0.0
    assert verdict.q3_answer([nowhere, walker, one_engine], floor) == "partly so far (3 of 5 runs measured)"
    assert verdict.q3_answer([nowhere], floor) == "no so far (1 of 5 runs measured)"
    text = verdict.verdict_markdown(groups, [])
    assert "| cross-engine ga:integral | 1 of 3 | 1 of 3 | 0 [0, 0.85] |" in text
    # without a flat ga:integral run there is no floor, and no retention is counted yet
    assert math.isnan(verdict.floor_of(_groups([], [], [walker]))[0])
    assert math.isnan(walker.retention_above(math.nan)) and verdict.q3_answer([walker], math.nan) == "not yet"


def test_the_moonshot_names_one_gait_that_walks_not_one_poor_on_its_nominal_trial():
    poor_nominal = _gait("ga-sensory-seed1", 0.00044, 0.00040, 0.000083)  # keeps 4.8 of little: below the floor
    walker = _gait("ga-integral-seed3", 0.0021, 0.0019, 0.0025)  # keeps 0.76
    better = _gait("ga-integral-seed4", 0.0024, 0.0023, 0.0025)  # keeps 0.92
    floor = verdict.floor_of(_groups(FLAT_GAITS, [], []))[0]
    group, method, chosen = verdict.moonshot_gait(_groups(FLAT_GAITS, [poor_nominal, walker], []), floor)
    assert (group, method, chosen) == ("robust", "ga:integral", walker)  # the flat gaits keep 0.33 at most
    text = verdict.moonshot_text((group, method, chosen), floor, 3)
    assert f"robust `ga:integral` ga-integral-seed3, {0.0019 / 0.0025:.3f}" in text
    assert f"not met: {0.9 - 0.0019 / 0.0025:.3f} short of 0.9" in text
    assert verdict.moonshot_gait(_groups(FLAT_GAITS, [walker], [better]), floor)[2] is better
    assert "): met." in verdict.moonshot_text(("cross-engine", "ga:integral", better), floor, 3)
    # none walks: the nearest to the floor is reported, the moonshot not met
    found = verdict.moonshot_gait(_groups([], [poor_nominal], []), floor)
    assert found[2] is poor_nominal
    assert re.search(r"not met: no gait walks in both engines; the nearest, robust `ga:integral` ga-sensory-seed1, "
                     r"reaches 0\.0004 in its lower engine, 0\.57 of the floor", verdict.moonshot_text(found, floor, 3))
