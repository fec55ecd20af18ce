"""The steer-vs-rl verdict (issue 48, item 5), by the rule of README.md, from the committed files.

    python experiments/steer-vs-rl/analyse.py experiments/steer-vs-rl [--seeds 0 1 2 3 4]

Reads every ``library-seedN/courses.json`` and ``ppo/ppo-seedN/courses.json`` (``humanoid-crawl
courses``' scores on the held-out suite; scores of another suite are refused), the libraries'
``library.json`` (their gaits and the budget their evolution spent) and the PPO runs'
``result.json`` (the budget they spent), and writes ``verdict.md`` and ``verdict.json`` into the
folder. A run of the expected seeds (``--seeds``, default 0 to 4) without scores is left out
and named. Runs nothing.
"""

from __future__ import annotations

import json
import math
import statistics
import sys
from pathlib import Path
from typing import Any

from optimizers.common.reporting.intervals import holm, improvement_intervals, permutation_p, reaches, smallest_p
from optimizers.library import load_library
from optimizers.library.course_scores import ENGINES, read_scores

GOALS = {"pybullet": 0.80, "mujoco": 0.60}
"""Issue 48's goal: the share of held-out waypoints the library reaches, per engine."""
METHODS = {"library": "library-seed", "ppo": "ppo/ppo-seed"}
"""The two methods and their runs' folder prefixes (PPO's runs are one ``compare``'s folders)."""
SEEDS = (0, 1, 2, 3, 4)
"""The seeds a method runs (docs/fairness.md: 5 seeds a method)."""
DOES_ITS_COMMAND = {"forwards": ("forward_m_per_s", 1), "backwards": ("forward_m_per_s", -1),
                    "turn_left": ("yaw_rad_per_s", 1), "turn_right": ("yaw_rad_per_s", -1)}
"""A gait does its command when its measured motion has the command's sign: forward speed for
forwards and backwards, yaw rate (left positive) for the turns."""
ROWS = tuple(("library", "ppo", engine) for engine in ENGINES)
"""The family: library > PPO on the share of waypoints reached, in each engine."""


def _runs(folder: Path, prefix: str) -> dict[int, dict[str, Any]]:
    out = {}
    for scores in sorted(folder.glob(f"{prefix}*/courses.json")):
        seed = int(scores.parent.name[len(Path(prefix).name):])
        out[seed] = read_scores(scores)
    return out


def _median_ratio(a: float | None, b: float | None) -> float | str | None:
    """A's median over B's; "undefined" when B's is 0 (a method that reaches no waypoint)."""
    if a is None or b is None:
        return None
    return a / b if b else "undefined (B's median is 0)"


def _plain(value: Any) -> Any:
    """``value`` with every non-finite float as None: JSON has no NaN."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _spent(folder: Path, method: str, seed: int) -> float | None:
    """Simulated seconds the run's training spent: a library's evolution, a PPO run's budget used."""
    run = folder / f"{METHODS[method]}{seed}"
    if method == "library":
        return float(load_library(run / "library.json").budget_sim_seconds.get("evolution", math.nan))
    result = run / "result.json"
    return float(json.loads(result.read_text()).get("sim_seconds_used", math.nan)) if result.exists() else None


def _gait_use(doc: dict[str, Any], engine: str, limit: float) -> dict[str, float]:
    """Share of the suite's followed time each gait played (a gait plays from its switch to the
    next, the last to the course's end: its time when done, else the time limit)."""
    seconds: dict[str, float] = {}
    for course in doc["engines"][engine]["courses"]:
        end = course["time"] if course["time"] is not None else limit
        switches = course["gaits"] + [[end, None]]
        for (start, gait), (stop, _) in zip(switches, switches[1:]):
            key = gait or "let go"
            seconds[key] = seconds.get(key, 0.0) + max(0.0, stop - start)
    total = sum(seconds.values()) or 1.0
    return {k: v / total for k, v in sorted(seconds.items())}


def analyse(folder: Path, seeds: tuple[int, ...] = SEEDS) -> dict[str, Any]:
    runs = {method: _runs(folder, prefix) for method, prefix in METHODS.items()}
    left_out = [f"{METHODS[m]}{s}" for m in METHODS for s in seeds if s not in runs[m]]
    shares = {engine: {m: [runs[m][s]["engines"][engine]["summary"]["share_reached"] for s in sorted(runs[m])
                           if engine in runs[m][s]["engines"]] for m in METHODS} for engine in ENGINES}
    rows, p_values = [], []
    for a, b, engine in ROWS:
        x, y = shares[engine][a], shares[engine][b]
        judged = len(x) >= 2 and len(y) >= 2
        p = permutation_p(x, y) if judged else math.nan
        interval = improvement_intervals({a: x, b: y}).get((a, b)) if judged else None
        median_a, median_b = (statistics.median(v) if v else None for v in (x, y))
        rows.append({"a": a, "b": b, "engine": engine, "runs": [len(x), len(y)],
                     "median_a": median_a, "median_b": median_b,
                     "p_a_above_b": None if interval is None else interval.to_dict(), "p": p,
                     "ratio_of_medians": _median_ratio(median_a, median_b),
                     "smallest_p": smallest_p(len(x), len(y)) if judged else None})
        p_values.append(p)
    for row, adjusted in zip(rows, holm(p_values)):
        row["p_adjusted"] = adjusted
        if not math.isfinite(adjusted):
            row["reading"] = "not judged"
        elif reaches(adjusted):
            row["reading"] = "holds" if row["median_a"] > row["median_b"] else "separated the other way"
        else:
            row["reading"] = "not separated"
    per_run = {}
    for method in METHODS:
        for seed, doc in sorted(runs[method].items()):
            limit = doc["settings"]["seconds"] or 60.0
            entry = {"method": method, "seed": seed, "spent_sim_seconds": _spent(folder, method, seed),
                     "engines": {e: part["summary"] for e, part in doc["engines"].items()}}
            if method == "library":
                entry["goal_met"] = all(e in doc["engines"] and doc["engines"][e]["summary"]["share_reached"] >= g
                                        for e, g in GOALS.items())
                entry["gait_use"] = {e: _gait_use(doc, e, limit) for e in doc["engines"]}
                library = load_library(folder / f"{METHODS[method]}{seed}" / "library.json")
                entry["gaits"] = [{"command": g.command, "forward_m_per_s": g.velocity_m_per_s[0],
                                   "left_m_per_s": g.velocity_m_per_s[1], "yaw_rad_per_s": g.yaw_rate_rad_per_s,
                                   "energy_per_cycle": g.energy_per_cycle} for g in library.gaits]
                for g in entry["gaits"]:
                    key, sign = DOES_ITS_COMMAND.get(g["command"], (None, 0))
                    g["does_its_command"] = None if key is None else sign * g[key] > 0
            per_run[f"{method}-seed{seed}"] = entry
    suites = {doc["suite"]["digest"] for m in runs.values() for doc in m.values()}
    if len(suites) > 1:
        raise ValueError(f"{folder}: the runs were scored on {len(suites)} different suites (sizes or versions); "
                         f"score them all with the same humanoid-crawl courses command")
    libraries = [run for run in per_run.values() if run["method"] == "library"]
    met = sum(run["goal_met"] for run in libraries)
    goal = None if not libraries else "yes" if met == len(seeds) else "partly" if met else "no"
    shown = max(((run["engines"].get("pybullet", {}).get("share_reached", -1.0), -run["seed"], name)
                 for name, run in per_run.items() if run["method"] == "library"), default=None)
    return {"rows": rows, "runs": per_run, "goals": GOALS, "suite": next(iter(suites), None), "seeds": list(seeds),
            "left_out": left_out, "goal": {"answer": goal, "libraries_meeting": met, "libraries": len(seeds)},
            "shown": None if shown is None else shown[2]}


COMMAND_DONE = {True: ", does its command", False: ", **does not do its command**", None: ""}


def _ratio(value: float | str | None) -> str:
    return value if isinstance(value, str) else _num(value, 2)


def _pct(value: float | None) -> str:
    return "-" if value is None else f"{100 * value:.0f} %"


def _num(value: float | None, digits: int) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value:.{digits}f}"


def markdown(result: dict[str, Any]) -> str:
    lines = ["# steer-vs-rl: the verdict", "",
             "By the rule of README.md (stated before the runs), from the committed files "
             "(`python experiments/steer-vs-rl/analyse.py experiments/steer-vs-rl`).", "",
             "## The rows (share of held-out waypoints reached; exact two-sided permutation p, Holm over the rows)", "",
             "| row | engine | runs | median A | median B | A / B | P(A > B) [95 %] | p | p (Holm) | reading |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in result["rows"]:
        pi = r["p_a_above_b"]
        pab = "-" if pi is None else f"{pi['value']:.2f} [{pi['low']:.2f}, {pi['high']:.2f}]"
        lines.append(f"| {r['a']} > {r['b']} | {r['engine']} | {r['runs'][0]} v {r['runs'][1]} | {_pct(r['median_a'])} "
                     f"| {_pct(r['median_b'])} | {_ratio(r['ratio_of_medians'])} | {pab} | {_num(r['p'], 3)} | {_num(r['p_adjusted'], 3)} | {r['reading']} |")
    if result["left_out"]:
        lines += ["", "Left out, not scored (unfinished, failed or not run): "
                  + ", ".join(f"`{name}`" for name in result["left_out"]) + "."]
    lines += ["", "## Every run on the suite", "",
              "| run | training sim s | engine | waypoints reached | courses done | median time s | median N·m·s/m "
              "| median path/line | divergences |", "|---|---|---|---|---|---|---|---|---|"]
    for name, run in result["runs"].items():
        for engine, s in run["engines"].items():
            lines.append(f"| {name} | {_num(run['spent_sim_seconds'], 0)} | {engine} | {s['waypoints_reached']} / "
                         f"{s['waypoints']} ({_pct(s['share_reached'])}) | {s['courses_done']} / {s['courses']} "
                         f"| {_num(s['median_time_s'], 1)} | {_num(s['median_energy_per_metre'], 0)} "
                         f"| {_num(s['median_path_ratio'], 2)} | {s['divergences']} |")
    goal = result["goal"]
    lines += ["", f"## Issue 48's goal: {_pct(GOALS['pybullet'])} in PyBullet, {_pct(GOALS['mujoco'])} in MuJoCo", "",
              f"**{goal['answer'] or 'not judged'}**: {goal['libraries_meeting']} of the {goal['libraries']} "
              f"libraries meet it (yes: all, partly: some, no: none).", ""]
    for name, run in result["runs"].items():
        if run["method"] != "library":
            continue
        lines.append(f"- **{name}**: goal {'met' if run['goal_met'] else 'not met'}. Its gaits (per cycle of 1 s, "
                     f"measured in the motion each was evolved for) and the share of the followed time each played:")
        for g in run["gaits"]:
            use = ", ".join(f"{e} {_pct(u.get(g['command']))}" for e, u in run["gait_use"].items())
            lines.append(f"  - `{g['command']}`: forward {g['forward_m_per_s']:+.3f} m/s, left "
                         f"{g['left_m_per_s']:+.3f} m/s, yaw {g['yaw_rad_per_s']:+.3f} rad/s, "
                         f"{g['energy_per_cycle']:.0f} N·m·s a cycle{COMMAND_DONE[g['does_its_command']]}; played {use}")
    return "\n".join(lines) + "\n"


def main(argv: list[str]) -> int:
    import argparse

    parser = argparse.ArgumentParser(prog="analyse.py", description="The steer-vs-rl verdict, from the committed files.")
    parser.add_argument("folder", type=Path)
    parser.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS), help="the seeds a method runs (0 to 4)")
    args = parser.parse_args(argv)
    folder = args.folder
    result = _plain(analyse(folder, tuple(args.seeds)))
    if not result["runs"]:
        print(f"{folder}: no scored runs yet (no */courses.json)", file=sys.stderr)
        return 1
    (folder / "verdict.json").write_text(json.dumps(result, indent=1, allow_nan=False) + "\n")
    (folder / "verdict.md").write_text(markdown(result))
    print(markdown(result), end="")
    print(f"wrote {folder / 'verdict.md'} and {folder / 'verdict.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
