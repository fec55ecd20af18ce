"""The HTML report of a comparison folder: ``report.html``, one self-contained file.

It holds, with every image embedded (it opens offline, sent on its own): the problem, budget,
seeds and provenance (commit, package versions, machine, evaluator: the ``comparison.json``
that ``compare`` writes, and the same of the code that wrote the report); the summary table
with the interquartile mean and its interval (:mod:`.intervals`); the probability of
improvement of each optimiser over each other; the curves and the performance profile; each
optimiser's best gait (the run with the highest final fitness) as an animation and a strip,
with the gait exported beside them as a looping .glb and .bvh (links to ``report_media/``);
the robustness suite where the final evaluations hold it; each run's ``run.json`` and a link
to its folder.

The page is a Jinja2 template (``templates/report.html.j2``) with autoescaping on: every string
from a run folder (optimiser names, options, errors) is text in the page, never markup. It
has no script. Gait animations are rendered once per ``best.json`` and kept in
``report_media/`` under a name made from the file's hash, so a rerun of ``summary`` renders
only the bests that changed.
"""

from __future__ import annotations

import base64
import hashlib
import io
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..contract.problem import DIVERGED_FITNESS
from ..storage.provenance import provenance
from ..storage.records import Comparison
from ..storage.results import write_text
from ..storage.run_files import check_real_dir, exists, read_bytes, read_comparison, read_run_spec
from ..trials.robustness import CONDITIONS
from .report import (COLUMNS, CROSS_ENGINE_NOTE, cross_engine_columns, divergences, energy_heading, format_number,
                     improvement_table, interval_cell, median_cell, separation_note, separation_table, transfer_engines)

REPORT_FILE = "report.html"
MEDIA_DIR = "report_media"
GAIT_FPS = 10
"""Frames per second of the embedded gait animations: a 20 s trial is 200 frames, about 1 MB."""
STRIP_FRAMES = 6
TEMPLATE = "report.html.j2"


IMAGE_SIGNATURES = {"image/png": (b"\x89PNG\r\n\x1a\n",), "image/gif": (b"GIF87a", b"GIF89a")}
MAX_IMAGE_SIDE = 32_768
"""Pixels, the widest or tallest image embedded (a 6-frame strip of 4096-pixel frames is 24,576)."""


def _image(path: Path, mime: str) -> bytes | None:
    """The bytes of the image at ``path`` if it is what ``mime`` says (signature, header and
    size checked by Pillow), else None: a cached file that is not is rendered again. A link or
    any other non-regular file there is refused (:mod:`.run_files`)."""
    from PIL import Image

    data = read_bytes(path)
    if not data.startswith(IMAGE_SIGNATURES[mime]):
        return None
    try:
        with Image.open(io.BytesIO(data)) as image:
            ok = image.format == mime.split("/")[1].upper() and max(image.size) <= MAX_IMAGE_SIDE
    except Exception:  # Pillow's errors for a malformed image are of many kinds
        return None
    return data if ok else None


def _data_uri(path: Path, mime: str) -> str | None:
    """``path``'s image as a data URI (None where there is none, or it is not the image it claims)."""
    if not exists(path):
        return None
    data = _image(path, mime)
    return None if data is None else f"data:{mime};base64," + base64.b64encode(data).decode("ascii")


def _cached(path: Path, mime: str) -> bool:
    """Whether the cached medium ``path`` is there and is what it claims; a bad one is removed
    (the name itself: a link is refused before, by :func:`_image`), to be rendered again."""
    if not exists(path):
        return False
    if _image(path, mime) is not None:
        return True
    path.unlink()
    return False


def _gait_media(run_dir: Path, media: Path, allow_env_ids: tuple[str, ...] = ()) -> dict[str, Any]:
    """The animation and strip of ``run_dir``'s best, rendered once per best.json and frame
    settings (the hash of both names the files). A cached file is used only if it is a regular
    file that is the image it claims to be; a link there is refused, a file that is not an
    image is rendered again."""
    from ..gaits.replay import replay

    best = run_dir / "best.json"
    key = hashlib.sha256(read_bytes(best) + f"{GAIT_FPS}/{STRIP_FRAMES}".encode()).hexdigest()[:16]
    gif, strip = media / f"{run_dir.name}-{key}.gif", media / f"{run_dir.name}-{key}.png"
    check_real_dir(media)
    have_gif, have_strip = _cached(gif, "image/gif"), _cached(strip, "image/png")
    try:
        if not (have_gif and have_strip):  # the missing ones, from one trial
            replay(best, gif=None if have_gif else gif, fps=GAIT_FPS, allow_env_ids=allow_env_ids,
                   strip=None if have_strip else strip, strip_frames=STRIP_FRAMES)
    except Exception as e:  # a best that cannot be replayed is said so in the page; the rest is shown
        return {"error": " ".join(f"{type(e).__name__}: {e}".split())}
    return {"gif": _data_uri(gif, "image/gif"), "strip": _data_uri(strip, "image/png"), "error": None,
            **_gait_exports(run_dir, media, key, allow_env_ids)}


EXPORT_SIGNATURES = {".glb": b"glTF", ".bvh": b"HIERARCHY"}
"""The first bytes of each exported format, by which a cached export is known."""


def _gait_exports(run_dir: Path, media: Path, key: str, allow_env_ids: tuple[str, ...] = ()) -> dict[str, Any]:
    """The best's gait exported as a looping .glb and .bvh (:mod:`.export`, at its defaults)
    into ``media``, the missing ones from one trial, once per best.json: the files' names
    relative to the report, and the loop's note (read back from the .glb's ``asset.extras``). A
    failed export is said, not raised."""
    from ..gaits.export import export_gaits

    files = {suffix: media / f"{run_dir.name}-{key}{suffix}" for suffix in EXPORT_SIGNATURES}
    try:
        missing = [(suffix[1:], path) for suffix, path in files.items()
                   if not (exists(path) and read_bytes(path)[:len(EXPORT_SIGNATURES[suffix])] == EXPORT_SIGNATURES[suffix])]
        if missing:
            export_gaits(run_dir / "best.json", missing, allow_env_ids=allow_env_ids)
        note = _glb_loop_note(read_bytes(files[".glb"]))
    except Exception as e:  # a gait that cannot be exported is said so beside its animation
        return {"exports": None, "export_error": " ".join(f"{type(e).__name__}: {e}".split())}
    return {"exports": {suffix[1:]: f"{MEDIA_DIR}/{path.name}" for suffix, path in files.items()},
            "export_note": note, "export_error": None}


def _glb_loop_note(data: bytes) -> str:
    """The loop's note that :func:`~.export.export_gait` put in a .glb's ``asset.extras``."""
    length = int.from_bytes(data[12:16], "little")
    doc = json.loads(data[20:20 + length])
    return str(doc["asset"]["extras"]["humanoid_crawl_gait"]["loop"]["note"])


def _environment():
    import jinja2

    return jinja2.Environment(loader=jinja2.PackageLoader("optimizers.common.reporting", "templates"),
                              autoescape=True, undefined=jinja2.StrictUndefined,
                              trim_blocks=True, lstrip_blocks=True)


def report_context(comparison: Comparison, rows: Sequence[dict[str, Any]], title: str,
                   gaits: bool = True, allow_env_ids: tuple[str, ...] = ()) -> dict[str, Any]:
    """Everything the template shows, as plain data (strings and numbers)."""
    out = comparison.out_dir
    # a run refused before it claimed its folder (one in use by another command) has no run.json
    specs = {r.run_dir.name: read_run_spec(r.run_dir) if exists(r.run_dir / "run.json") else {}
             for r in comparison.runs}
    first = next((s for s in specs.values() if s), {})
    media = out / MEDIA_DIR
    best_gaits = []
    for label in dict.fromkeys(r.label for r in comparison.runs):
        done = [r for r in comparison.runs if r.label == label and r.run_dir.name in comparison.final
                and math.isfinite(comparison.final[r.run_dir.name]["fitness"])]
        if not done:
            continue
        top = max(done, key=lambda r: comparison.final[r.run_dir.name]["fitness"])
        entry = {"label": label, "run": top.run_dir.name,
                 "fitness": format_number(comparison.final[top.run_dir.name]["fitness"])}
        shown = _gait_media(top.run_dir, media, allow_env_ids) if gaits else {"error": "not rendered", "exports": None}
        if gaits and shown["error"]:
            comparison.notes.append(f"{top.run_dir / 'best.json'}: its gait is not shown in the report: {shown['error']}")
        best_gaits.append({**entry, **shown})
    summary = [{"optimizer": r["optimizer"], "runs": r["runs"], "failed": r["failed"],
                "iqm": interval_cell(r["fitness_iqm"], r["fitness_iqm_low"], r["fitness_iqm_high"]),
                **{k: median_cell(r, k) for k in COLUMNS},
                "sim_seconds": format_number(r["sim_seconds_median"]),
                "wall_seconds": format_number(r["wall_seconds_median"])}
               for r in rows]
    has_suite = any("suite" in f for f in comparison.final.values())
    robustness = [{"optimizer": r["optimizer"], "cells": [format_number(r[f"suite_{c}_median"]) for c in CONDITIONS],
                   **{k: median_cell(r, k) for k in ("robust_fitness", "retention")}} for r in rows] if has_suite else []
    runs = []
    for r in comparison.runs:
        final = comparison.final.get(r.run_dir.name)
        options = specs[r.run_dir.name].get("options") or {}
        runs.append({"name": r.run_dir.name, "label": r.label, "seed": r.seed, "status": r.status,
                     "options": ", ".join(f"{k}={v}" for k, v in options.items()) or "-",
                     "error": r.error or "", "fitness": format_number(final["fitness"]) if final else "-",
                     "retention": format_number(final["retention"]) if final and "retention" in final else "-",
                     "spec": json.dumps(specs[r.run_dir.name], indent=2, sort_keys=False)})
    both = cross_engine_columns(comparison)
    both_engines = [{"optimizer": r["optimizer"], "cells": [median_cell(r, k) for k, _ in both]} for r in rows]
    engines = transfer_engines(comparison)
    transfer = [{"optimizer": r["optimizer"],
                 "cells": [median_cell(r, f"transfer_{e}_{k}") for e in engines for k in ("fitness", "kept")]}
                for r in rows] if engines else []
    budgets = sorted({s.get("budget_sim_seconds") for s in specs.values() if s.get("budget_sim_seconds")})
    made = read_comparison(out)
    return {
        "title": title,
        "folder": out.name,
        "problem": json.dumps(first.get("problem", {}), indent=2),
        "budget": ", ".join(f"{b:g} sim s" for b in budgets) or "-",
        "seeds": ", ".join(str(s) for s in sorted({r.seed for r in comparison.runs})),
        "optimizers": [r["optimizer"] for r in rows],
        "made": json.dumps(made, indent=2) if made else None,
        "this_report": json.dumps(provenance(), indent=2),
        "summary": summary,
        "energy_heading": energy_heading(comparison),
        "improvement_labels": [r["optimizer"] for r in rows],
        "improvement": improvement_table(rows) if len(rows) > 1 else [],
        "separations": separation_table(comparison),
        "separation_note": separation_note(),
        "curves": _data_uri(out / "curves.png", "image/png"),
        "profile": _data_uri(out / "profile.png", "image/png"),
        "conditions": CONDITIONS,
        "robustness": robustness,
        "both_engines_head": [head for _, head in both],
        "both_engines": both_engines if both else [],
        "both_engines_note": CROSS_ENGINE_NOTE[0].upper() + CROSS_ENGINE_NOTE[1:],
        "transfer_engines": engines,
        "transfer": transfer,
        "diverged": [{"run": n, "where": w, "trials": k, "reason": why} for n, w, k, why in divergences(comparison)],
        "diverged_fitness": f"{DIVERGED_FITNESS:g}",
        "gaits": best_gaits,
        "runs": runs,
    }


def write_report(comparison: Comparison, rows: Sequence[dict[str, Any]], title: str, gaits: bool = True,
                 allow_env_ids: tuple[str, ...] = ()) -> Path:
    """Write ``report.html`` into the comparison folder (atomically) and return its path."""
    page = _environment().get_template(TEMPLATE).render(**report_context(comparison, rows, title, gaits,
                                                                         allow_env_ids))
    path = comparison.out_dir / REPORT_FILE
    write_text(path, page)
    return path
