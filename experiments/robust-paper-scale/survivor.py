"""What a surviving gait looks like (issue 51, item 4): the moonshot's gait (``verdict.py``), a
strip of it in each engine side by side, and its suite table.

    python experiments/robust-paper-scale/survivor.py            # from the repository's root
    python experiments/robust-paper-scale/survivor.py --flat F --flat-mujoco M --robust R --cross C --out DIR

It reads the gaits ``verdict.py`` reads (every finished run of the three folders, of any method
there, not only the verdict's; a candidate has the robustness suite in both engines) and writes
``survivor.md`` and ``survivor.png`` into ``--out`` (default: this folder). Unlike ``verdict.py``
it simulates: two trials, one in each engine, to draw them.

**Which gait**: the moonshot's, by the one rule ``verdict.py`` reports it by
(:func:`verdict.moonshot_gait`): of the gaits that walk in both engines (robust fitness in each at
least the floor, :data:`verdict.FLOOR_FRACTION` of the flat ``ga:integral`` runs' median nominal
fitness), the one that keeps the most of its nominal efficiency in its worse engine (the
lower engine's robust fitness / its PyBullet nominal fitness); if none walks, the one of the
highest lower engine's robust fitness, said to be below the floor. The issue asks what a gait
that survives looks like: one that walks in whichever engine treats it worse, and keeps its
walk across the suite's worlds and the change of engine; a gait robust in one engine only, or
one that keeps its fitness only because it had little, is not it.

**The strips.** Its best.json replayed on its problem's nominal world (``replay --nominal``: the
suite's ``nominal`` condition, the paper's exact start on the flat plane, where the robust
fitness's conditions each change one thing), once in PyBullet (top) and once in the MuJoCo twin
(bottom), :data:`STRIP_FRAMES` frames from start to end of the 20 s trial at equal steps; each
trial's efficiency is checked against the suite's own ``nominal`` entry, so the picture is the
trial the table scores.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from optimizers.common.gaits.replay import replay, write_png  # noqa: E402
from optimizers.common.storage.results import write_text  # noqa: E402
from optimizers.common.trials.robustness import CONDITIONS  # noqa: E402
from verdict import (ENGINES, HERE, MOONSHOT, Gait, add_folder_arguments, campaign_gaits, floor_of,  # noqa: E402
                     moonshot_gait)

STRIP_FRAMES = 6
"""Frames a strip, start to end (the report's and ``replay --strip``'s default)."""


def _cell(condition: dict) -> str:
    if "fitness" not in condition:
        return f"skipped ({condition.get('skipped', 'not run')})"
    text = f"{condition['fitness']:.4g}"
    return text + (f" ({condition['diverged']} diverged)" if condition.get("diverged") else "")


def survivor_markdown(group: str, method: str, g: Gait, png: str, seen: dict[str, dict], floor: float) -> str:
    """The page: which gait and why, the strips, its suite table in both engines."""
    lower = g.lower
    why = (f"the moonshot's measure, the lower engine's robust fitness over the PyBullet nominal one, "
           f"{g.survival:.3f} against its {MOONSHOT:g}, the highest of the gaits that walk in both engines (robust "
           f"fitness in each at least the floor, {floor:.4g})") if g.walks(floor) else (
        f"no gait walks in both engines (robust fitness in each at least the floor, "
        + (f"{floor:.4g}" if floor == floor else "not known yet: no flat `ga:integral` run")
        + f"): this is the one of the highest lower engine's robust fitness, below the floor; its moonshot "
        f"measure {g.survival:.3f}")
    title = "The surviving gait" if g.walks(floor) else "No gait walks in both engines; the nearest"
    lines = [f"# {title}: {group} `{method}`, {g.run}", "",
             "Written by `python experiments/robust-paper-scale/survivor.py` from the runs' files (README, "
             f"*Files*), the moonshot's gait: {why}. Lower engine's robust fitness {lower:.4g} (PyBullet "
             f"{g.robust['pybullet']:.4g}, MuJoCo {g.robust['mujoco']:.4g}); transfer retention both ways "
             f"{g.both_ways:.3f}.", "",
             f"![{g.run} in PyBullet (top) and MuJoCo (bottom)]({png})", "",
             f"Top: PyBullet; bottom: the MuJoCo twin. Each the nominal trial (the paper's exact start on the flat "
             f"plane, {seen[ENGINES[0]]['time']:.0f} s), {STRIP_FRAMES} frames from start to end: efficiency "
             + ", ".join(f"{seen[e]['efficiency']:.4g} in {e}" for e in ENGINES)
             + ", each the suite's `nominal` entry below.", "",
             "Its robustness suite (fitness, the mean over the condition's episodes; robust = median over the "
             "conditions but nominal):", "",
             "| condition | PyBullet | MuJoCo |", "|---|---|---|"]
    for c in CONDITIONS:
        lines.append(f"| {c} | " + " | ".join(_cell(g.suites[e].get(c, {})) for e in ENGINES) + " |")
    lines.append("| **robust fitness** | " + " | ".join(f"**{g.robust[e]:.4g}**" for e in ENGINES) + " |")
    return "\n".join(lines) + "\n"


def draw(g: Gait, png: Path) -> dict[str, dict]:
    """The strips of ``g`` in both engines, stacked into ``png``; the two trials' measures.
    ValueError when a trial is not the suite's nominal one (the picture would not be the scored trial)."""
    import imageio.v3 as iio
    import numpy as np

    seen, images = {}, []
    with tempfile.TemporaryDirectory() as tmp:
        for e in ENGINES:
            strip = Path(tmp) / f"{e}.png"
            seen[e] = replay(g.run_dir / "best.json", strip=strip, strip_frames=STRIP_FRAMES, nominal=True,
                             env_kwargs={"engine": e})
            images.append(iio.imread(strip))
            scored = g.suites[e]["nominal"]["fitness"]
            if seen[e]["efficiency"] != scored:
                raise ValueError(f"{g.run_dir}: its nominal trial in {e} scores {seen[e]['efficiency']!r}, its suite "
                                 f"{scored!r}: the run's files are not of this code")
    write_png(png, np.concatenate(images, axis=0))
    return seen


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_folder_arguments(parser)
    parser.add_argument("--out", type=Path, default=HERE, help="where survivor.md and survivor.png go")
    args = parser.parse_args(argv)
    try:
        groups, _ = campaign_gaits(args.flat, args.flat_mujoco, args.robust, args.cross, every_method=True)
        floor, _ = floor_of(groups)
        found = moonshot_gait(groups, floor)
        if found is None:
            print("survivor: no gait is measured in both engines yet; nothing written")
            return 0
        group, method, g = found
        args.out.mkdir(parents=True, exist_ok=True)
        seen = draw(g, args.out / "survivor.png")
    except ValueError as e:  # a malformed file, or runs of other code: one line naming it
        parser.error(str(e))
    write_text(args.out / "survivor.md", survivor_markdown(group, method, g, "survivor.png", seen, floor))
    print(f"wrote {args.out / 'survivor.md'} and survivor.png: {group} {method} {g.run}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
