"""Write the site's Results pages (docs/results/*.md) from the campaigns' committed files.

Every table on a results page is generated here from files under ``experiments/``: a headline
table from each ``summary.json``, then the campaign's own ``summary.md``, ``verdict.md``,
``claims.md``, ``paper_table.md``, ``transfer.md``, ``sweep.md`` ... included as they are, after
the campaign's narrative (``experiments/<campaign>/README.md``), for a campaign under way a
table of its runs so far (each run folder's state, from its own files), then its committed figures,
shown from copies under ``docs/results/media/<campaign>/`` that this script writes (the site
cannot reach ``experiments/``). Nothing on those pages is typed or copied by hand, so a page
cannot drift from its campaign: ``tests/test_docs.py`` regenerates every page and compares, the
figures' copies byte for byte, and finds every number of a page in that campaign's files.

    python docs/gen_results.py           # write the pages
    python docs/gen_results.py --check   # exit 1, naming the stale pages, if any differ (make docs)
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

from optimizers.common.storage.results import write_bytes

ROOT = Path(__file__).resolve().parent.parent
EXPERIMENTS = ROOT / "experiments"
RESULTS = ROOT / "docs" / "results"


@dataclass(frozen=True)
class Campaign:
    """One results page: a campaign (or a family of them) under ``experiments/``."""

    slug: str
    """The page's file name, ``docs/results/<slug>.md``."""
    title: str
    """The page's heading."""
    readme: str | None = None
    """The campaign's narrative, a path under ``experiments/``, included first."""
    summaries: tuple[str, ...] = ()
    """``summary.json`` files, paths under ``experiments/``: one headline table each."""
    files: tuple[str, ...] = ()
    """Committed tables, paths under ``experiments/``, included as they are, in this order."""
    code: tuple[str, ...] = field(default=())
    """Committed plain-text outputs (TOML, logs), included as code blocks."""
    figures: tuple[str, ...] = field(default=())
    """Committed images (PNG), paths under ``experiments/``, shown last, each captioned with its
    path; the page shows the copy :func:`media` names."""
    progress: tuple[str, ...] = field(default=())
    """Globs of run folders under ``experiments/`` (a campaign under way): one row each in a table
    of the runs so far (:func:`progress_table`), from their own files."""

    def run_folders(self) -> list[Path]:
        """The run folders :attr:`progress` names, in order, each once."""
        found: list[Path] = []
        for pattern in self.progress:
            found += [d for d in sorted(EXPERIMENTS.glob(pattern)) if (d / "run.json").is_file() and d not in found]
        return found

    def sources(self) -> list[Path]:
        """Every committed text file the page is made from (its figures are :func:`media`'s)."""
        names = ([self.readme] if self.readme else []) + list(self.summaries) + list(self.files) + list(self.code)
        runs = [d / f for d in self.run_folders() for f in RUN_PROGRESS_FILES if (d / f).is_file()]
        return [EXPERIMENTS / name for name in names] + runs


RUN_PROGRESS_FILES = ("run.json", "result.json", "final.json", "curve.jsonl")
"""What a row of the runs-so-far table is read from: the plan, the end, the final evaluation, the curve."""


def figure_copy(campaign: Campaign, name: str) -> Path:
    """Where the site's copy of a campaign's figure goes: ``docs/results/media/<slug>/``, the
    path under the campaign's folder flattened into one file name (``/`` becomes ``--``)."""
    inside = name.split("/", 1)[1] if name.startswith(campaign.slug + "/") else name
    return RESULTS / "media" / campaign.slug / inside.replace("/", "--")


FOUR_BODIES = ("paper", "human", "human-springs", "muscles")
"""four-bodies' bodies, in its README's order."""


def best_strip(body: str) -> str:
    """The strip of a four-bodies body's best run, the one of the highest final fitness (its
    committed ``final.json``): the one strip of the body the campaign commits."""
    finals = sorted((EXPERIMENTS / "four-bodies" / body).glob("*-seed*/final.json"))
    best = max(finals, key=lambda f: json.loads(f.read_text())["fitness"])
    return f"four-bodies/{body}/{best.parent.name}/strip.png"

CAMPAIGNS = (
    Campaign("quick-paper", "quick-paper: GA versus CMA-ES versus PPO at the quick budget",
             readme="quick-paper/README.md", summaries=("quick-paper/summary.json",),
             files=("quick-paper/summary.md", "quick-paper/transfer.md")),
    Campaign("quick-robust", "quick-robust: the robust problem at the quick budget",
             readme="quick-robust/README.md", summaries=("quick-robust/summary.json",),
             files=("quick-robust/summary.md", "quick-robust/flat_bests_on_robust_worlds.md")),
    Campaign("quick-sensory", "quick-sensory: sensor nodes on the paper's problem",
             readme="quick-sensory/README.md", summaries=("quick-sensory/summary.json",),
             files=("quick-sensory/summary.md",)),
    Campaign("flat-5-generations", "flat-5-generations: the flat problem at the robust runs' generations (a control)",
             readme="flat-5-generations/README.md", summaries=("flat-5-generations/summary.json",), files=("flat-5-generations/summary.md",)),
    Campaign("paper-figures-small", "paper-figures-small: the paper's figures at small scale",
             readme="paper-figures-small/README.md",
             summaries=("paper-figures-small/runs-small/fig4/summary.json",
                        "paper-figures-small/runs-small/fig7/summary.json"),
             files=("paper-figures-small/paper_table.md", "paper-figures-small/claims.md",
                    "paper-figures-small/runs-small/fig4/summary.md", "paper-figures-small/runs-small/fig4/transfer.md",
                    "paper-figures-small/runs-small/fig7/summary.md", "paper-figures-small/runs-small/fig7/transfer.md")),
    Campaign("sweeps", "Sweeps: the fairness rule's tuning (sweep-ga, sweep-cma, sweep-ppo)",
             files=("sweep-ga/sweep.md", "sweep-cma/sweep.md", "sweep-ppo/sweep.md"), code=("tuned.toml",)),
    Campaign("paper-budget", "paper-budget: GA versus CMA-ES versus PPO at the paper budget",
             readme="paper-budget/README.md", summaries=("paper-budget/summary.json",),
             files=("paper-budget/verdict.md", "paper-budget/summary.md", "paper-budget/runs.md")),
    Campaign("paper-budget-v2", "paper-budget-v2: the paper-budget verdict by the fairness rule's second edition",
             readme="paper-budget-v2/README.md", progress=("paper-budget-v2/*-seed*",),
             files=("paper-budget-v2/sweep-ga/sweep.md", "paper-budget-v2/sweep-cma/sweep.md",
                    "paper-budget-v2/sweep-ppo/sweep.md"), code=("paper-budget-v2/tuned.toml",)),
    Campaign("sample-efficiency", "sample-efficiency: GA, CMA-ES, PPO and SAC where RL's sample efficiency should show",
             readme="sample-efficiency/README.md"),
    Campaign("robust-paper-scale", "robust-paper-scale: robust and cross-engine training at the paper budget",
             readme="robust-paper-scale/README.md"),
    Campaign("four-bodies", "four-bodies: what the body changes (muscles, human strengths, springs)",
             readme="four-bodies/README.md",
             summaries=tuple(f"four-bodies/{b}/summary.json" for b in FOUR_BODIES),
             files=("four-bodies/bodies.md", *(f"four-bodies/{b}/summary.md" for b in FOUR_BODIES)),
             figures=tuple(best_strip(b) for b in FOUR_BODIES)),
    Campaign("steer-vs-rl", "steer-vs-rl: a steered gait library against PPO on held-out courses",
             readme="steer-vs-rl/README.md"),
    Campaign("paper-figures", "paper-figures: the paper's figures at its scale",
             readme="paper-figures/README.md",
             summaries=("paper-figures/runs-paper/fig4/summary.json", "paper-figures/runs-paper/fig7/summary.json"),
             files=("paper-figures/paper_table.md", "paper-figures/claims.md", "paper-figures/direction.md",
                    "paper-figures/runs-paper/fig4/summary.md", "paper-figures/runs-paper/fig4/transfer.md",
                    "paper-figures/runs-paper/fig7/summary.md", "paper-figures/runs-paper/fig7/transfer.md",
                    "paper-figures/runs.md"),
             progress=("paper-figures/runs-paper/fig4/*-seed[3-9]", "paper-figures/runs-paper/fig7/*-seed[3-5]")),
    Campaign("flail-100nm", "flail-100nm: the 100 N·m gaits that exploit the integrator",
             readme="flail-100nm/README.md", summaries=("flail-100nm/summary.json", "flail-100nm-distance/summary.json"),
             files=("flail-100nm/summary.md", "flail-100nm/transfer.md",
                    "flail-100nm-distance/summary.md", "flail-100nm-distance/transfer.md"),
             code=("flail-100nm/physics_rates.txt",)),
    Campaign("sensor-scales", "sensor-scales: the scales of the sensor channels",
             readme="sensor-scales/README.md", files=("sensor-scales/sensor_scales.md",)),
)

HEADLINE = (  # (column heading, summary.json key prefix); a column shows median [q1, q3]
    ("final fitness", "fitness"),
    ("robust fitness", "robust_fitness"),
    ("retention", "retention"),
    ("kept in MuJoCo", "transfer_mujoco_kept"),
)


def number(value: float) -> str:
    """A summary.json value as the headline table shows it: four significant digits."""
    return f"{value:.4g}"


def headline_table(path: Path) -> str:
    """The headline table of one summary.json: per optimiser, median [IQR] of its measures."""
    rows = json.loads(path.read_text())
    columns = [(title, key) for title, key in HEADLINE if any(f"{key}_median" in row for row in rows)]
    lines = ["| optimizer | runs (failed) | " + " | ".join(title for title, _ in columns) + " |",
             "|---" * (len(columns) + 2) + "|"]
    for row in rows:
        cells = [f"`{row['optimizer']}`", f"{row['runs']} ({row['failed']})"]
        for _, key in columns:
            if row.get(f"{key}_median") is None:
                cells.append("-")
            else:
                cells.append(f"{number(row[f'{key}_median'])} "
                             f"[{number(row[f'{key}_q1'])}, {number(row[f'{key}_q3'])}]")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def progress_table(campaign: Campaign) -> str:
    """One row per run folder of a campaign under way: finished (its ``result.json`` says done:
    the final and robust fitness of its ``final.json``), failed, or under way (the last line of
    its ``curve.jsonl``: the simulated seconds spent and the best so far), against the budget of
    its ``run.json``. Runs not yet begun have no folder, so no row."""
    lines = ["| run | state | simulated s of budget | best so far | final fitness | robust fitness |",
             "|---|---|---|---|---|---|"]
    for run in campaign.run_folders():
        budget = json.loads((run / "run.json").read_text())["budget_sim_seconds"]
        result = json.loads((run / "result.json").read_text()) if (run / "result.json").is_file() else None
        final = json.loads((run / "final.json").read_text()) if (run / "final.json").is_file() else None
        curve = (run / "curve.jsonl").read_text().splitlines() if (run / "curve.jsonl").is_file() else []
        last = json.loads(curve[-1]) if curve else {}
        if result is not None and result.get("status") == "done":
            state, spent, best = "finished", result["sim_seconds_used"], result["best_fitness"]
        elif result is not None:
            state, spent, best = result.get("status", "failed"), result.get("sim_seconds_used"), result.get("best_fitness")
        else:
            state, spent, best = "under way", last.get("sim_seconds"), last.get("best")
        if state == "under way" and "generation" in last:
            state = f"under way, generation {last['generation']}"
        done = final is not None and state == "finished"
        cells = [f"`{run.relative_to(EXPERIMENTS).as_posix()}`", state,
                 "-" if spent is None else f"{spent:,.0f} of {budget:,.0f}",
                 "-" if best is None else number(best),
                 number(final["fitness"]) if done else "-",
                 number(final["robust_fitness"]) if done and final.get("robust_fitness") is not None else "-"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def demoted(text: str, by: int = 2) -> str:
    """A committed file's Markdown with its headings pushed below the page's own."""
    return re.sub(r"^(#+) ", lambda m: "#" * min(6, len(m.group(1)) + by) + " ", text, flags=re.M)


def narrative(path: Path) -> str:
    """A campaign README (or experiments/README.md) without its title, its links to the site's
    pages made relative to docs/results/."""
    text = path.read_text()
    text = re.sub(r"\A# .*\n+", "", text)
    return text.replace("](../../docs/", "](../").replace("](../docs/", "](../")


def source_link(name: str) -> str:
    return f"`experiments/{name}`"


def render(campaign: Campaign) -> str:
    """The whole page of one campaign, as Markdown."""
    parts = [f"# {campaign.title}",
             "<!-- Generated by docs/gen_results.py from the files named on this page: do not edit. -->"]
    if campaign.readme:
        parts.append(narrative(EXPERIMENTS / campaign.readme).rstrip())
    if campaign.summaries:
        parts.append("## Headline (generated from summary.json)")
        parts.append("Median [interquartile range] over the seeds of each run's final evaluation; "
                     "retention is robust fitness over nominal fitness.")
        for name in campaign.summaries:
            parts.append(f"From {source_link(name)}:")
            parts.append(headline_table(EXPERIMENTS / name))
    if campaign.progress:
        parts.append("## Runs so far (generated from each run's files)")
        parts.append("Each run folder's state as committed: a finished run's final evaluation "
                     "(`final.json`), an unfinished one's last generation (`curve.jsonl`). A run not "
                     "yet begun has no folder and no row.")
        parts.append(progress_table(campaign))
    for name in campaign.files:
        parts.append(f"## {source_link(name)}")
        parts.append(demoted((EXPERIMENTS / name).read_text()).rstrip())
    for name in campaign.code:
        parts.append(f"## {source_link(name)}")
        parts.append("```text\n" + (EXPERIMENTS / name).read_text().rstrip() + "\n```")
    if campaign.figures:
        parts.append("## Figures")
        for name in campaign.figures:
            parts.append(f"![{source_link(name)}]({figure_copy(campaign, name).relative_to(RESULTS).as_posix()})\n"
                         f"{source_link(name)}")
    return "\n\n".join(parts) + "\n"


def render_index() -> str:
    """The Results section's first page: one line per campaign, then experiments/README.md."""
    parts = ["# Results",
             "<!-- Generated by docs/gen_results.py from experiments/: do not edit. -->",
             "One page per committed campaign under `experiments/`. Every table on these pages is "
             "generated from the campaign's committed files (`docs/gen_results.py`, checked by "
             "`tests/test_docs.py`); the prose around them is each campaign's `README.md`."]
    parts.append("\n".join(f"- [{c.title}]({c.slug}.md)" for c in CAMPAIGNS))
    parts.append("## How the campaigns are run and committed (`experiments/README.md`)")
    parts.append(demoted(narrative(EXPERIMENTS / "README.md"), by=1).rstrip())
    return "\n\n".join(parts) + "\n"


def render_transfer() -> str:
    """Every campaign's transfer to the MuJoCo twin in one table: per optimiser, the median
    [IQR] of the fitness its bests keep there (``summary.json``'s ``transfer_mujoco_kept``)."""
    lines = ["| campaign | optimizer | runs | kept in MuJoCo, median [IQR] |", "|---|---|---|---|"]
    for campaign in CAMPAIGNS:
        for name in campaign.summaries:
            for row in json.loads((EXPERIMENTS / name).read_text()):
                if row.get("transfer_mujoco_kept_median") is None:
                    continue
                cell = (f"{number(row['transfer_mujoco_kept_median'])} [{number(row['transfer_mujoco_kept_q1'])}, "
                        f"{number(row['transfer_mujoco_kept_q3'])}]")
                lines.append(f"| [{campaign.slug}]({campaign.slug}.md) | `{row['optimizer']}` | {row['runs']} | {cell} |")
    return "\n\n".join([
        "# Transfer to the MuJoCo twin",
        "<!-- Generated by docs/gen_results.py from each campaign's summary.json: do not edit. -->",
        "Each campaign's bests replayed in the MuJoCo twin (`humanoid-crawl transfer DIR --engine mujoco`): "
        "the fraction of its fitness a best keeps there, over the seeds of each optimiser. Each run's "
        "numbers are in its campaign's `transfer.md`, on its page.",
        "\n".join(lines)]) + "\n"


BRIEF = "## Results in brief"


def _section(text: str, heading: str, where: str) -> tuple[int, int]:
    """Where the section ``heading`` of ``text`` starts and where the next ``## `` heading starts."""
    start = text.find(heading + "\n")
    if start < 0:
        raise ValueError(f"{where} has no {heading!r} section")
    end = text.find("\n## ", start + len(heading))
    return start, len(text) if end < 0 else end + 1


def render_home() -> str:
    """The site's home page with the README's *Results in brief*, its ``docs/`` links made the
    site's: the results are stated once, in the README, and the home page repeats them exactly."""
    readme = (ROOT / "README.md").read_text()
    start, end = _section(readme, BRIEF, "README.md")
    brief = readme[start:end]
    others = [link for link in re.findall(r"\]\(([^)#]+)", brief) if not link.startswith(("docs/", "http"))]
    if others:
        raise ValueError(f"README.md's {BRIEF!r} links outside docs/ ({', '.join(others)}): the site has no such page")
    brief = brief.replace("](docs/", "](").replace(
        BRIEF + "\n", BRIEF + "\n\n<!-- Generated by docs/gen_results.py from README.md's section: edit it there. -->\n", 1)
    home = (ROOT / "docs" / "index.md").read_text()
    start, end = _section(home, BRIEF, "docs/index.md")
    return home[:start] + brief + home[end:]


def pages() -> dict[Path, str]:
    """Every results page, by its path (and the home page's results in brief, the README's)."""
    out = {RESULTS / "index.md": render_index(), RESULTS / "transfer.md": render_transfer(),
           ROOT / "docs" / "index.md": render_home()}
    out.update({RESULTS / f"{c.slug}.md": render(c) for c in CAMPAIGNS})
    return out


def media() -> dict[Path, bytes]:
    """Every figure's copy for the site, by its path: the committed image's bytes."""
    return {figure_copy(c, name): (EXPERIMENTS / name).read_bytes() for c in CAMPAIGNS for name in c.figures}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="write nothing; exit 1 if a page is stale")
    args = parser.parse_args(argv)
    stale = []
    outputs: dict[Path, bytes] = {path: text.encode() for path, text in pages().items()}
    outputs.update(media())
    for path, data in outputs.items():
        if not path.exists() or path.read_bytes() != data:
            stale.append(path)
            if not args.check:
                write_bytes(path, data)  # atomic: a reader sees the old page or the new one
    known = set(outputs)
    for path in sorted((RESULTS / "media").rglob("*")) if (RESULTS / "media").is_dir() else []:
        if path.is_file() and path not in known:  # a figure its campaign no longer names
            stale.append(path)
            if not args.check:
                path.unlink()
    if args.check and stale:
        names = ", ".join(str(p.relative_to(ROOT)) for p in stale)
        print(f"stale results pages or figures: {names}; run `python docs/gen_results.py`", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
