"""The tuning rule: every method gets the same small, charged sweep, chosen by a stated rule.

A sweep runs one optimiser entry with each setting of a small grid of its options (every
combination, in the order given: put the default first), on the comparison's problem, for
``seeds`` seeds at a small budget, each setting into a compare folder of its own
(``out/NN-key=value/``, with its table and report). Every trial of every run is charged like
any other and the sweep's total simulated seconds are reported beside the choice.

**The rule.** The chosen setting is the one with the highest median final fitness over its
seeds (the statistic the comparison tables lead with), among the settings whose runs all
finished with a finite fitness; a tie goes to the setting earlier in the grid, so with the
default first a sweep that finds nothing better keeps the default. The sweep's optimiser
seeds start at :data:`SWEEP_SEED_BASE`, apart from a comparison's 0, 1, 2, ..., and its final
evaluations draw their worlds from
:data:`~optimizers.common.robustness.VALIDATION_SEED_BASE`, apart from the comparison's held-out
ones (on the paper's deterministic problem every trial is the same world anyway): tuning never
chooses on the runs or the worlds the verdict is measured on.

It writes ``out/sweep.json`` and ``out/sweep.md`` (every setting, its runs, median [IQR] and
IQM of the final fitness, simulated seconds used; the choice and the options to pass to
``compare``). A rerun reuses every finished run, like ``compare``.
"""

from __future__ import annotations

import itertools
import json
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .intervals import iqm_intervals
from .problem import Budget, Problem
from .records import Comparison
from .run_files import read_json
from .results import write_json, write_text
from .robustness import VALIDATION_SEED_BASE
from .runner import RunSpec, parse_entry, plan

SWEEP_SEED_BASE = 100
"""A sweep's seeds are 100, 101, ...: never a comparison's (0, 1, 2, ...)."""
SWEEP_SUITE_EPISODES = 1
"""Episodes per drawing robustness condition in a sweep's final evaluations (the choice reads
only the nominal fitness; one episode keeps the suite's check that the best runs)."""


@dataclass
class SweepResult:
    entry: str
    settings: list[dict[str, Any]]
    rows: list[dict[str, Any]]
    chosen: int | None
    """Index of the chosen setting in ``settings``; None if no setting finished all its runs."""
    sim_seconds: float
    out_dir: Path

    @property
    def chosen_options(self) -> dict[str, Any] | None:
        return None if self.chosen is None else dict(self.settings[self.chosen])


def grid_settings(grid: Mapping[str, Sequence[Any]]) -> list[dict[str, Any]]:
    """Every combination of the grid's values, the first value of each key first."""
    if not grid:
        raise ValueError("a sweep needs at least one option with values, e.g. --grid sigma0=[0.15,0.3,0.6]")
    for key, values in grid.items():
        if isinstance(values, (str, bytes)) or not isinstance(values, Sequence) or len(values) < 1:
            raise ValueError(f"sweep option {key!r} needs a list of values, e.g. {key}=[0.1,0.2]; got {values!r}")
        if len({json.dumps(v, sort_keys=True) for v in values}) != len(values):
            raise ValueError(f"sweep option {key!r} lists a value twice: {list(values)!r}")
    keys = list(grid)
    return [dict(zip(keys, combo)) for combo in itertools.product(*(grid[k] for k in keys))]


def setting_folder(index: int, setting: Mapping[str, Any]) -> str:
    """``03-sigma0=0.6``: the setting's place in the grid and its values, safe as a folder name."""
    text = ",".join(f"{k}={json.dumps(v) if not isinstance(v, str) else v}" for k, v in setting.items())
    return f"{index:02d}-" + re.sub(r"[^A-Za-z0-9_.=,+-]", "_", text)[:120]


def _median_iqr(values: Sequence[float]) -> tuple[float, float, float]:
    if not values:
        return math.nan, math.nan, math.nan
    q1, med, q3 = np.percentile(values, [25, 50, 75])
    return float(med), float(q1), float(q3)


def sweep(entry: str, grid: Mapping[str, Sequence[Any]], problem: Problem, budget: Budget, seeds: int,
          out_dir: str | Path, *, base_options: Mapping[str, Any] | None = None, evaluator: str = "process",
          workers: int | None = None, ray_address: str | None = None, progress: bool = False,
          suite_episodes: int = SWEEP_SUITE_EPISODES, trust_checkpoint: bool = False) -> SweepResult:
    """Run ``entry`` with every setting of ``grid`` (on top of ``base_options``) for ``seeds``
    seeds from :data:`SWEEP_SEED_BASE`, and choose by the module's rule. Every run of every
    setting is checked before any starts (an unknown option, a bad value: one line)."""
    from .comparison import compare

    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise ValueError(f"a sweep needs seeds >= 1; got {seeds!r}")
    settings = grid_settings(grid)
    seed_list = [SWEEP_SEED_BASE + i for i in range(seeds)]
    name, preset = parse_entry(entry)
    for setting in settings:  # every setting parses before anything runs
        for s in seed_list:
            plan(RunSpec(name, problem, budget, s, preset, {**dict(base_options or {}), **setting}))
    out_dir = Path(out_dir)
    rows, spent = [], 0.0
    for i, setting in enumerate(settings):
        folder = out_dir / setting_folder(i, setting)
        comparison: Comparison = compare([entry], problem, budget, seed_list, folder,
                                         options={entry: {**dict(base_options or {}), **setting}},
                                         evaluator=evaluator, workers=workers, ray_address=ray_address,
                                         progress=progress, trust_checkpoint=trust_checkpoint,
                                         suite_episodes=suite_episodes, final_seed_base=VALIDATION_SEED_BASE)
        done = [r for r in comparison.runs if r.status == "done" and r.run_dir.name in comparison.final]
        scores = [float(comparison.final[r.run_dir.name]["fitness"]) for r in done]
        done = [r for r, f in zip(done, scores) if math.isfinite(f)]
        scores = [f for f in scores if math.isfinite(f)]
        spent += sum(r.sim_seconds_used for r in comparison.runs)
        med, q1, q3 = _median_iqr(scores)
        iqm = iqm_intervals({"x": scores})["x"]
        rows.append({"setting": dict(setting), "folder": folder.name, "runs": len(comparison.runs),
                     "failed": len(comparison.runs) - len(done), "fitness": scores,
                     "fitness_median": med, "fitness_q1": q1, "fitness_q3": q3,
                     "fitness_iqm": iqm.value, "fitness_iqm_low": iqm.low, "fitness_iqm_high": iqm.high,
                     "sim_seconds": sum(r.sim_seconds_used for r in comparison.runs)})
    eligible = [i for i, r in enumerate(rows) if r["failed"] == 0 and r["fitness"]]
    chosen = max(eligible, key=lambda i: (rows[i]["fitness_median"], -i)) if eligible else None
    result = SweepResult(entry, settings, rows, chosen, spent, out_dir)
    _write(result, problem, budget, seed_list, dict(base_options or {}))
    return result


def _fmt(x: float) -> str:
    return "-" if x != x else f"{x:.4g}"


def _write(result: SweepResult, problem: Problem, budget: Budget, seeds: list[int], base: dict[str, Any]) -> None:
    chosen = result.chosen_options
    write_json(result.out_dir / "sweep.json", {
        "entry": result.entry, "base_options": base, "problem": problem.to_dict(),
        "budget_sim_seconds": budget.sim_seconds, "seeds": seeds,
        "rule": "highest median final fitness over seeds, among settings whose runs all finished with a "
                "finite fitness; ties to the setting earlier in the grid",
        "final_seed_base": VALIDATION_SEED_BASE,
        "settings": result.rows, "chosen": result.chosen, "chosen_options": chosen,
        "sim_seconds_total": result.sim_seconds})
    lines = [f"Sweep of {result.entry}: {len(result.settings)} setting(s) x {len(seeds)} seed(s) "
             f"({', '.join(map(str, seeds))}) at {budget.sim_seconds:g} sim s a run; "
             f"{result.sim_seconds:g} sim s charged in all.", "",
             "| setting | runs (failed) | final fitness, median [IQR] | IQM [95% CI] | sim s used | chosen |",
             "|---|---|---|---|---|---|"]
    for i, r in enumerate(result.rows):
        text = ", ".join(f"{k}={v}" for k, v in r["setting"].items())
        ci = "" if r["fitness_iqm_low"] != r["fitness_iqm_low"] else \
            f" [{_fmt(r['fitness_iqm_low'])}, {_fmt(r['fitness_iqm_high'])}]"
        lines.append(f"| {text} | {r['runs']} ({r['failed']}) | {_fmt(r['fitness_median'])} "
                     f"[{_fmt(r['fitness_q1'])}, {_fmt(r['fitness_q3'])}] | {_fmt(r['fitness_iqm'])}{ci} "
                     f"| {r['sim_seconds']:g} | {'yes' if i == result.chosen else ''} |")
    lines.append("")
    if chosen is None:
        lines.append("No setting finished all its runs: nothing is chosen.")
    else:
        lines.append("Rule: the highest median final fitness over the seeds, among settings whose runs all "
                     "finished; a tie goes to the earlier setting. Chosen, for compare's TOML:")
        lines += ["", "```toml", *_toml_table(result.entry, {**base, **chosen}), "```"]
    write_text(result.out_dir / "sweep.md", "\n".join(lines) + "\n")


def _toml_value(value: Any) -> str | None:
    """``value`` in TOML, or None if TOML has no form for it (None, NaN, infinities, tables)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int) or (isinstance(value, float) and math.isfinite(value)):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # a JSON string is a TOML basic string
    if isinstance(value, (list, tuple)):
        items = [_toml_value(v) for v in value]
        return None if None in items else "[" + ", ".join(items) + "]"  # type: ignore[arg-type]
    return None


def _toml_table(entry: str, options: Mapping[str, Any], strict: bool = False) -> list[str]:
    """``[options."entry"]`` and one ``key = value`` line per option. An option TOML cannot
    hold (``None``, say) is a comment naming the flag that gives it, or with ``strict`` an error."""
    lines = [f'[options."{entry}"]']
    for key, value in options.items():
        text = _toml_value(value)
        if text is None:
            flag = f"--option {entry}.{key}={json.dumps(value)}"
            if strict:
                raise ValueError(f"option {key}={value!r} of {entry} has no TOML form; give it on the command line "
                                 f"({flag})")
            lines.append(f"# {key}: no TOML form; give {flag}")
        else:
            lines.append(f"{key} = {text}")
    return lines


def tuned_toml(sweep_files: Sequence[str | Path]) -> str:
    """compare's TOML of the settings that sweeps chose (each ``sweep.json``'s entry and its
    chosen options over its base ones): the tuned settings of the fairness rule, for
    ``compare --config``. A sweep that chose nothing, or two sweeps of one entry, is an error."""
    tables, entries = [], set()
    for file in sweep_files:
        try:
            doc = read_json(Path(file))
            entry, chosen, base = doc["entry"], doc["chosen_options"], doc.get("base_options") or {}
        except (OSError, ValueError, KeyError, TypeError) as e:
            raise ValueError(f"{file}: not a sweep.json ({type(e).__name__}: {e})") from None
        if chosen is None:
            raise ValueError(f"{file}: the sweep of {entry} chose nothing (no setting finished all its runs)")
        if entry in entries:
            raise ValueError(f"{file}: a second sweep of {entry}; give one per entry")
        entries.add(entry)
        try:
            table = _toml_table(entry, {**base, **chosen}, strict=True)
        except ValueError as e:
            raise ValueError(f"{file}: {e}") from None
        tables.append("\n".join([f"# {file}: chosen by the rule in its sweep.md", *table]))
    return "\n\n".join(tables) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m optimizers.common.sweep SWEEP.json ...``: print :func:`tuned_toml` of them."""
    import argparse
    import sys

    parser = argparse.ArgumentParser(prog="python -m optimizers.common.sweep",
                                     description="compare's TOML of the settings that finished sweeps chose")
    parser.add_argument("sweeps", nargs="+", type=Path, help="sweep.json files, one per optimiser entry")
    args = parser.parse_args(argv)
    try:
        sys.stdout.write(tuned_toml(args.sweeps))
    except ValueError as e:
        parser.error(str(e))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
