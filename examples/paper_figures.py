"""Reproduce the two figures of Rosen (2008) with the oscillator-graph GA, through the harness.

    python examples/paper_figures.py                      # the small scale, 3 seeds (default)
    python examples/paper_figures.py --scale paper --seeds 3 --ray-address auto
    python examples/paper_figures.py --scale paper --fig4-seeds 10 --fig7-seeds 6   # seeds 0 .. N-1 a figure

Two comparisons (``optimizers.compare``), each preset x each seed, into ``--out``:

* Fig. 4: preset ``ga:distance`` on ``Problem(fitness="distance")``; ``fig4.png`` draws the best
  fitness (distance, m) over generations of every run, one line per seed (the paper shows three).
* Fig. 7: presets ``ga:efficiency``, ``ga:annealed``, ``ga:integral``, ``ga:symmetric`` and
  ``ga:antisymmetric`` on ``Problem(fitness="efficiency")``; ``fig7.png`` draws the mean fitness
  of the population over generations, per preset the median over seeds and the interquartile band.

``paper_table.md`` holds the final efficiency per Fig. 7 preset (the harness's final evaluation
of each run's best: median [IQR] over seeds), with final distance and energy; ``claims.md``
measures each of the paper's claims about the two figures and judges it by a stated rule
(``paper_claims.py``). Each preset's problem fitness comes from ``PRESET_FITNESS``. The runs go
to ``OUT/runs-<scale>/fig4|fig7``; finished runs are reused, so a rerun resumes where it stopped.

Scales (§2.3 gives the paper's; trials are always 20 s):

* ``paper``: population 100 (20 survivors x 4 offspring), 100 generations, budget ``paper``
  (200,000 sim s; a run needs 100 + 99 x 80 = 8,020 trials = 160,400 sim s, as survivors are
  not simulated again). Annealing as §2.4: temperature 2.0, x 0.98 per generation.
* ``small`` (default): population 20 (4 survivors x 4 offspring), 15 generations, 3 seeds.
  The budget is exactly what the generations need: (20 + 14 x 16) trials x 20 s = 4,880 sim s
  per run (18 runs: 87,840 sim s). So that annealing still spans the run, the decay is scaled:
  §2.4 says the temperature starts at 2.0 and "by the 100th generation it was down to about
  25%" (2.0 x 0.98^99 = 0.27), so ``temperature_decay = (0.27 / 2.0) ** (1 / (generations - 1))``
  = 0.867 for 15 generations, taking the temperature from 2.0 to 0.27 over the run.
* ``tiny`` (for the test only): population 5 (1 x 4), 2 generations, 2 s trials (start point
  at 0.5 s), 1 seed, serial evaluator, one episode per robustness condition.
"""

from __future__ import annotations

import argparse
import io
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from optimizers import Budget, Comparison, Problem, compare, load_curve
from optimizers.common.cli import interrupted_exit_code, restore_signals, stop_signals_as_interrupts
from optimizers.common.reporting.report import summary_rows
from optimizers.common.storage.results import write_bytes, write_text
from optimizers.oscillator_ga import PRESET_FITNESS
from paper_claims import write_claims

FIG4_PRESETS = ("distance",)
FIG7_PRESETS = ("efficiency", "annealed", "integral", "symmetric", "antisymmetric")
COLOURS = {"efficiency": "tab:orange", "annealed": "tab:red", "integral": "tab:green",
           "symmetric": "tab:purple", "antisymmetric": "lightskyblue"}  # as in the paper's Fig. 7
FINAL_TEMPERATURE = 0.27
"""§2.4: 2.0 x 0.98^99, "about 25%" of the start by the 100th generation."""


@dataclass(frozen=True)
class Scale:
    survivors: int
    offspring_per_survivor: int
    generations: int
    seeds: int
    episode_seconds: float = 20.0
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    budget: str | None = None
    """A budget preset name; None: exactly what the generations need."""
    evaluator: str = "process"
    paper_annealing: bool = False
    """True: §2.4's 0.98 per generation; False: a decay that takes 2.0 to 0.27 over ``generations``."""
    suite_episodes: int | None = None
    """Episodes per drawing condition of the robustness suite in the final evaluation; None:
    the harness's default (10)."""

    @property
    def population(self) -> int:
        return self.survivors * (1 + self.offspring_per_survivor)

    def options(self) -> dict[str, Any]:
        """GAConfig overrides for this scale (the paper's own values at paper scale)."""
        options: dict[str, Any] = {"population_size": self.population, "survivors": self.survivors,
                                   "offspring_per_survivor": self.offspring_per_survivor,
                                   "generations": self.generations}
        if not self.paper_annealing and self.generations > 1:  # 2.0 -> 0.27 over the run, as §2.4
            options["temperature_decay"] = (FINAL_TEMPERATURE / 2.0) ** (1 / (self.generations - 1))
        return options

    def sim_seconds_per_run(self) -> float:
        """Generation 0 simulates the whole population, each later one only the new offspring (§2.3)."""
        trials = self.population + (self.generations - 1) * self.survivors * self.offspring_per_survivor
        return trials * self.episode_seconds

    def budget_(self) -> Budget:
        return Budget.parse(self.budget) if self.budget else Budget(self.sim_seconds_per_run())

    def problem(self, fitness: str) -> Problem:
        return Problem(episode_seconds=self.episode_seconds, env_kwargs=self.env_kwargs, fitness=fitness)


SCALES = {
    "paper": Scale(survivors=20, offspring_per_survivor=4, generations=100, seeds=3, budget="paper",
                   paper_annealing=True),
    "small": Scale(survivors=4, offspring_per_survivor=4, generations=15, seeds=3),
    "tiny": Scale(survivors=1, offspring_per_survivor=4, generations=2, seeds=1, episode_seconds=2.0,
                  env_kwargs={"start_time": 0.5}, evaluator="serial", suite_episodes=1),
}


def run_figure(presets: Sequence[str], scale: Scale, seeds: int, out_dir: Path, **where: Any) -> Comparison:
    """One harness comparison of ``ga:<preset>`` for every preset x seed, on the presets' fitness."""
    fitness = {PRESET_FITNESS[p] for p in presets}
    if len(fitness) != 1:
        raise ValueError(f"presets {presets} are meant for different fitnesses {fitness}")
    entries = [f"ga:{p}" for p in presets]
    comparison = compare(entries, scale.problem(fitness.pop()), scale.budget_(), list(range(seeds)), out_dir,
                         options={e: scale.options() for e in entries}, suite_episodes=scale.suite_episodes,
                         **where)
    for r in comparison.failed:
        print(f"warning: {r.run_dir} failed: {r.error}", file=sys.stderr)
    return comparison


def _done_curves(comparison: Comparison, label: str) -> list[tuple[int, list[dict[str, Any]]]]:
    return [(r.seed, load_curve(r.run_dir)) for r in comparison.runs
            if r.label == label and r.status == "done" and (r.run_dir / "curve.jsonl").exists()]


def _save(fig: Any, path: Path) -> None:
    """Write ``fig`` to ``path`` atomically (rendered in memory, then one rename): a crash or a
    kill never leaves half a picture."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    for ax in fig.axes:
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # generations are whole numbers
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format=Path(path).suffix.lstrip(".") or "png")
    plt.close(fig)
    write_bytes(path, buffer.getvalue())


def plot_fig4(comparison: Comparison, path: Path, title: str) -> None:
    """Fig. 4: the best distance of each run over generations."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4), dpi=120)
    for seed, curve in _done_curves(comparison, "ga:distance"):
        ax.plot([c["generation"] for c in curve], [c["best"] for c in curve], label=f"seed {seed}")
    ax.set(xlabel="generation", ylabel="best fitness: distance (m)", title=title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    _save(fig, path)


def plot_fig7(comparison: Comparison, path: Path, title: str) -> None:
    """Fig. 7: mean population fitness over generations, per preset median over seeds and IQR band."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4), dpi=120)
    for preset in FIG7_PRESETS:
        curves = [c for _, c in _done_curves(comparison, f"ga:{preset}")]
        if not curves:
            continue
        n = min(len(c) for c in curves)  # generations every seed has reached
        ys = np.array([[line["population_mean"] for line in c[:n]] for c in curves])
        q1, med, q3 = np.nanpercentile(ys, [25, 50, 75], axis=0)
        x = [line["generation"] for line in curves[0][:n]]
        ax.plot(x, med, color=COLOURS[preset], label=f"{preset} (n={len(curves)})")
        ax.fill_between(x, q1, q3, color=COLOURS[preset], alpha=0.2, linewidth=0)
    ax.set(xlabel="generation", ylabel="mean population fitness: efficiency", title=title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    _save(fig, path)


def _cell(row: dict[str, Any], key: str) -> str:
    return f"{row[f'{key}_median']:.4g} [{row[f'{key}_q1']:.4g}, {row[f'{key}_q3']:.4g}]"


def write_table(fig7: Comparison, fig4: Comparison, path: Path, scale_name: str) -> None:
    """Final efficiency per Fig. 7 preset (the harness's final evaluation), median [IQR] over seeds."""
    rows = {r["optimizer"]: r for r in summary_rows(fig7)}
    base = rows.get("ga:efficiency", {}).get("fitness_median", float("nan"))
    lines = [f"Final evaluation of each run's best, median [IQR] over seeds ({scale_name} scale).", "",
             "| preset | runs (failed) | efficiency | x efficiency preset | distance m | energy N·m·s |",
             "|---|---|---|---|---|---|"]
    for preset in FIG7_PRESETS:
        r = rows[f"ga:{preset}"]
        lines.append(f"| {preset} | {r['runs']} ({r['failed']}) | {_cell(r, 'fitness')} | "
                     f"{r['fitness_median'] / base:.2f} | {_cell(r, 'distance')} | {_cell(r, 'energy')} |")
    for r in summary_rows(fig4):
        lines += ["", f"Fig. 4 ({r['optimizer']}, fitness = distance): final distance {_cell(r, 'distance')} m "
                      f"over {r['runs']} run(s)."]
    write_text(path, "\n".join(lines) + "\n")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scale", choices=sorted(SCALES), default="small", metavar="{small,paper}",
                        help="small (default; see the module docstring) or paper (§2.3)")
    parser.add_argument("--seeds", type=int, help="seeds per preset, 0 .. N-1 (default 3)")
    parser.add_argument("--fig4-seeds", type=int, help="seeds of Fig. 4's preset (default: --seeds)")
    parser.add_argument("--fig7-seeds", type=int, help="seeds of each of Fig. 7's presets (default: --seeds)")
    parser.add_argument("--out", type=Path, default=Path("results/paper_figures"))
    parser.add_argument("--evaluator", choices=("serial", "process", "ray"), help="default process")
    parser.add_argument("--workers", type=int, help="worker processes / Ray actors (default: one per core)")
    parser.add_argument("--ray-address", help="join this Ray cluster (implies --evaluator ray)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    parser.add_argument("--trust-checkpoint", action="store_true",
                        help="resume from checkpoints this user's key did not sign (made on another machine): they "
                             "are pickles, and unpickling runs code")
    args = parser.parse_args(argv)

    scale = SCALES[args.scale]
    seeds = scale.seeds if args.seeds is None else args.seeds
    per_figure = {"fig4": seeds if args.fig4_seeds is None else args.fig4_seeds,
                  "fig7": seeds if args.fig7_seeds is None else args.fig7_seeds}
    for flag, n in (("--seeds", seeds), ("--fig4-seeds", per_figure["fig4"]), ("--fig7-seeds", per_figure["fig7"])):
        if n < 1:
            parser.error(f"{flag} must be >= 1; got {n}")
    where = {"evaluator": args.evaluator or ("ray" if args.ray_address else scale.evaluator),
             "workers": args.workers, "ray_address": args.ray_address, "progress": not args.no_progress,
             "trust_checkpoint": args.trust_checkpoint}
    runs = args.out / f"runs-{args.scale}"
    print(f"{args.scale} scale: population {scale.population}, {scale.generations} generations, "
          f"{scale.episode_seconds:g} s trials, {per_figure['fig4']} seed(s) for Fig. 4 and {per_figure['fig7']} a "
          f"preset for Fig. 7, budget {scale.budget_().sim_seconds:g} sim s "
          f"per run ({scale.sim_seconds_per_run():g} needed); runs in {runs}")

    previous = stop_signals_as_interrupts()  # SIGTERM stops a run as Ctrl-C does; the same command resumes it
    try:
        fig4 = run_figure(FIG4_PRESETS, scale, per_figure["fig4"], runs / "fig4", **where)
        fig7 = run_figure(FIG7_PRESETS, scale, per_figure["fig7"], runs / "fig7", **where)
    except KeyboardInterrupt as e:
        print("paper_figures: interrupted; rerun the same command to resume", file=sys.stderr)
        return interrupted_exit_code(e)
    finally:
        restore_signals(previous)
    import matplotlib

    matplotlib.use("Agg")
    def suffix(figure: str) -> str:
        return f"({args.scale} scale: population {scale.population}, {per_figure[figure]} seed(s))"

    plot_fig4(fig4, args.out / "fig4.png", f"Fig. 4: fitness = distance {suffix('fig4')}")
    plot_fig7(fig7, args.out / "fig7.png", f"Fig. 7: fitness = efficiency {suffix('fig7')}")
    write_table(fig7, fig4, args.out / "paper_table.md", args.scale)
    write_claims(fig4, fig7, args.out / "claims.md", args.scale)
    print(f"wrote {args.out / 'fig4.png'}, {args.out / 'fig7.png'}, {args.out / 'paper_table.md'}, "
          f"{args.out / 'claims.md'}")
    return 1 if fig4.failed or fig7.failed else 0


if __name__ == "__main__":
    sys.exit(main())
