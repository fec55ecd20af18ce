"""examples/paper_figures.py end to end at its tiny test scale (a few seconds of physics), and its
scales checked against the GA they configure."""

from __future__ import annotations

import json

import pytest

import paper_figures  # examples/ is on sys.path (conftest.py)
from optimizers.common.running.runner import RunSpec, plan
from optimizers.oscillator_ga import OscillatorGA


def _stamp(path):
    """Identity of a file's current version: a rewrite (a new file renamed in) changes the inode."""
    st = path.stat()
    return st.st_ino, st.st_mtime_ns, st.st_size


@pytest.mark.slow
def test_tiny_scale_draws_both_figures_and_the_table(tmp_path):
    out = tmp_path / "figures"
    assert paper_figures.main(["--scale", "tiny", "--out", str(out), "--no-progress"]) == 0

    assert (out / "fig4.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "fig7.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(out.glob(".*.tmp"))  # atomic writes leave no temporary files behind
    table = (out / "paper_table.md").read_text()
    rows = [line for line in table.splitlines() if line.startswith("| ") and not line.startswith("| preset")]
    assert [row.split("|")[1].strip() for row in rows] == list(paper_figures.FIG7_PRESETS)
    # one seed: every claim is measured and none is judged (tests/test_paper_claims.py judges them)
    claims_md = (out / "claims.md").read_text()
    verdicts = [line.rstrip(" |").split(" | ")[-1] for line in claims_md.splitlines()
                if line.startswith("| ") and not line.startswith("| claim")]
    assert verdicts == ["not judged: 1 finished run(s) (2 needed)"] * 2 \
        + ["not judged: 1 and 1 finished runs (2 each needed)"] * 12
    assert "Runs left out: none." in claims_md

    # every run ran all its generations and spent exactly its budget (survivors are not re-simulated)
    runs = out / "runs-tiny"
    folders = [runs / "fig4" / "ga-distance-seed0"] + [runs / "fig7" / f"ga-{p}-seed0"
                                                        for p in paper_figures.FIG7_PRESETS]
    for folder in folders:
        result = json.loads((folder / "result.json").read_text())
        spec = json.loads((folder / "run.json").read_text())
        assert result["status"] == "done" and result["generations"] == paper_figures.SCALES["tiny"].generations
        assert result["sim_seconds_used"] == pytest.approx(spec["budget_sim_seconds"], rel=1e-12)
        assert spec["problem"]["fitness"] == paper_figures.PRESET_FITNESS[spec["preset"]]

    # a rerun reuses the finished runs: none of their files is written again
    files = [folder / name for folder in folders for name in ("result.json", "curve.jsonl", "best.json", "run.json")]
    before = {f: _stamp(f) for f in files}
    assert paper_figures.main(["--scale", "tiny", "--out", str(out), "--no-progress"]) == 0
    assert {f: _stamp(f) for f in files} == before

    # more seeds for one figure (the added seeds a clean separation needs): its new run is made,
    # every finished run reused, the other figure left as it was
    assert paper_figures.main(["--scale", "tiny", "--out", str(out), "--no-progress", "--fig4-seeds", "2"]) == 0
    assert {f: _stamp(f) for f in files} == before
    assert json.loads((runs / "fig4" / "ga-distance-seed1" / "result.json").read_text())["status"] == "done"
    assert not (runs / "fig7" / "ga-efficiency-seed1").exists()
    verdicts = [line.rstrip(" |").split(" | ")[-1] for line in (out / "claims.md").read_text().splitlines()
                if line.startswith("| ") and not line.startswith("| claim")]
    assert not any(v.startswith("not judged") for v in verdicts[:2])  # Fig. 4's two rows, now of 2 runs
    assert verdicts[2:] == ["not judged: 1 and 1 finished runs (2 each needed)"] * 12


def _fake_run(scale: paper_figures.Scale, preset: str) -> tuple[OscillatorGA, float]:
    """The harness's ask/tell loop for one run at ``scale``, with made-up fitness instead of
    physics: the GA it configures, and the simulated seconds the run would be charged."""
    spec = RunSpec("ga", scale.problem(paper_figures.PRESET_FITNESS[preset]), scale.budget_(), 0, preset,
                   scale.options())
    ga = OscillatorGA(plan(spec).config, spec.problem, 0)
    charged = 0.0
    while not ga.done:
        controllers = ga.ask()
        cost = len(controllers) * scale.episode_seconds
        assert charged + cost <= spec.budget.sim_seconds, "a generation would not fit in the budget"
        charged += cost
        ga.tell(controllers, [float(i) for i in range(len(controllers))])
    return ga, charged


def test_small_scale_budget_is_exactly_what_its_generations_need():
    small = paper_figures.SCALES["small"]
    ga, charged = _fake_run(small, "efficiency")
    assert ga.done and ga.generation == small.generations == 15 and ga.config.population_size == 20
    assert charged == small.budget_().sim_seconds


@pytest.mark.parametrize("name", ["small", "paper"])
def test_annealing_spans_the_run_down_to_about_a_quarter(name):
    """§2.4: from 2.0 to "about 25%" by the last generation, at either scale."""
    scale = paper_figures.SCALES[name]
    spec = RunSpec("ga", scale.problem("efficiency"), scale.budget_(), 0, "annealed", scale.options())
    ga = OscillatorGA(plan(spec).config, spec.problem, 0)
    assert ga.temperature(0) == 2.0
    assert ga.temperature(scale.generations - 1) == pytest.approx(0.27, abs=0.005)


def test_sigterm_stops_the_figures_as_ctrl_c_does(tmp_path):
    """A campaign script stops paper_figures with SIGTERM: the run being made stops as on Ctrl-C
    (its evaluators closed, no traceback), the exit code is the shell's 128 + 15, and the same
    command resumes."""
    import signal
    import subprocess
    import sys
    import time

    from conftest import EXAMPLES

    out = tmp_path / "figures"
    proc = subprocess.Popen([sys.executable, str(EXAMPLES / "paper_figures.py"), "--scale", "tiny", "--out", str(out),
                             "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    curve = out / "runs-tiny" / "fig4" / "ga-distance-seed0" / "curve.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and not (curve.exists() and curve.read_text().strip()):
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "paper_figures: interrupted; rerun the same command to resume" in err and "Traceback" not in err
    assert not (out / "paper_table.md").exists()
