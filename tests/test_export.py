"""`humanoid-crawl export`: every controller kind, both engines, checked by the programs animators
use: Khronos's glTF validator (node), the PyPI `bvh` parser, and Blender (bpy) headless. A checker
that is missing here skips its test and says why; .ci/run installs them all."""

from __future__ import annotations

import hashlib
import importlib.util
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from humanoid_crawl_env.body import MOTOR_NAMES
from optimizers.common.cli import main
from optimizers.common.graphs.controller_files import load_controller
from optimizers.common.gaits.export import export_gait, export_gaits
from optimizers.common.gaits.gait_loop import DEFAULT_BASE_HZ, base_frequency_hz, cut_loop, remove_root_motion
from optimizers.common.gaits.motion import Motion, record

ROOT = Path(__file__).resolve().parents[1]
BESTS = {
    "open-loop graph": ROOT / "experiments/paper-budget/ga-integral-seed0/best.json",
    "cma bank": ROOT / "experiments/paper-budget/cma-seed0/best.json",
    "closed-loop graph": ROOT / "experiments/quick-robust/ga-sensory-seed0/best.json",
    "ppo policy": ROOT / "experiments/paper-budget/ppo-seed0/best.json",
}
ENGINES = ("pybullet", "mujoco")
VALIDATOR = ROOT / ".ci" / "gltf-validator" / "node_modules" / "gltf-validator"


def _validator_missing() -> str | None:
    if shutil.which("node") is None:
        return "node is not installed (.ci/run installs Debian's nodejs)"
    if not VALIDATOR.is_dir():
        return ("Khronos's gltf-validator is not installed: npm install --prefix .ci/gltf-validator "
                "gltf-validator (.ci/run does)")
    return None


def _blender_missing() -> str | None:
    if importlib.util.find_spec("bpy") is None:
        return ("bpy (Blender as a Python module, 4.2 LTS: a 350 MB wheel for Python 3.11 only) is not installed: "
                "pip install -c constraints.txt '.[blender]' (.ci/run does)")
    return None


def validate(*files: Path) -> list[dict]:
    run = subprocess.run(["node", str(ROOT / "tests" / "validate_gltf.js"), *map(str, files)], capture_output=True,
                         text=True, timeout=120, check=True)
    return [json.loads(line) for line in run.stdout.splitlines()]


def blender(file: Path, fps: int, render: Path | None = None) -> dict:
    args = [sys.executable, str(ROOT / "tests" / "blender_import.py"), str(file), str(fps)]
    run = subprocess.run(args + ([str(render)] if render else []), capture_output=True, text=True, timeout=300,
                         cwd=file.parent)
    lines = [line for line in run.stdout.splitlines() if line.startswith("BLENDER ")]
    assert run.returncode == 0 and lines, run.stderr[-2000:]
    return json.loads(lines[-1][len("BLENDER "):])


@pytest.fixture(scope="module")
def exports(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """Every controller kind in both engines, as a .glb; the open-loop graph and the bank in every format.
    Each kind's formats in one engine come from one trial (``export_gaits``, as ``export`` with
    several ``--out`` does; the one-file ``export_gait`` is tested below)."""
    out = tmp_path_factory.mktemp("exports")
    done = {}
    for kind, best in BESTS.items():
        for engine in ENGINES:
            formats = ("glb", "gltf", "bvh") if kind in ("open-loop graph", "cma bank") else ("glb", "bvh")
            outputs = [(fmt, out / f"{kind.replace(' ', '_')}-{engine}.{fmt}") for fmt in formats]
            for fmt, e in zip(formats, export_gaits(best, outputs, env_kwargs={"engine": engine}), strict=True):
                done[kind, engine, fmt] = e
    return done


def test_every_kind_and_engine_exports_a_loop_or_says_it_does_not_repeat(exports: dict) -> None:
    for (kind, engine, fmt), e in exports.items():
        assert e.path.exists() and e.provenance["engine"] == engine
        if e.loop.repeats:
            assert e.loop.first / 60 >= 2.0 and e.loop.cycles >= 1 and e.loop.seam is not None
            assert e.motion.frames == e.loop.frames == round(e.loop.cycles * 60 / e.loop.base_hz)
        else:
            assert "does not repeat" in e.loop.note and e.motion.frames == 20 * 60 + 1
    # the oscillator gaits repeat at 1 Hz; PPO's policy does not
    assert exports["open-loop graph", "pybullet", "glb"].loop.repeats
    assert exports["cma bank", "mujoco", "glb"].loop.repeats
    assert not exports["ppo policy", "pybullet", "glb"].loop.repeats


def test_gltf_asset_says_where_the_gait_came_from(exports: dict) -> None:
    from pygltflib import GLTF2

    e = exports["cma bank", "mujoco", "glb"]
    gltf = GLTF2.load_binary(str(e.path))
    extras = gltf.asset.extras["humanoid_crawl_gait"]
    assert extras["controller_sha256"] == hashlib.sha256(BESTS["cma bank"].read_bytes()).hexdigest()
    assert (extras["engine"], extras["seed"]) == ("mujoco", 0)
    assert gltf.asset.generator.startswith("humanoid-crawl ")
    assert len(gltf.nodes) == 15 and len(gltf.animations) == 1
    assert len(gltf.animations[0].channels) == 2 * 15
    assert sum(len(m.primitives) for m in gltf.meshes) == 15


def test_khronos_validator_finds_no_error_and_no_warning(exports: dict) -> None:
    missing = _validator_missing()
    if missing:
        pytest.skip(missing)
    files = [e.path for (_, _, fmt), e in exports.items() if fmt in ("glb", "gltf")]
    reports = validate(*files)
    assert len(reports) == len(files)
    for report in reports:
        assert (report["errors"], report["warnings"]) == (0, 0), report


@pytest.mark.parametrize("kind,engine", [("open-loop graph", "pybullet"), ("cma bank", "mujoco"),
                                         ("closed-loop graph", "pybullet"), ("ppo policy", "mujoco")])
def test_bvh_joint_angles_are_the_simulations(exports: dict, kind: str, engine: str) -> None:
    from bvh import Bvh

    from optimizers.common.gaits.bvh_export import joint_channels

    e = exports[kind, engine, "bvh"]
    controller, problem = load_controller(BESTS[kind])
    simulated = record(controller, problem.with_env_kwargs(engine=engine))  # the trial again, independently
    first = e.loop.first
    expected = simulated.joint_angles[first:first + e.motion.frames]
    parsed = Bvh(e.path.read_text())
    assert parsed.nframes == e.motion.frames and math.isclose(parsed.frame_time, 1 / 60, rel_tol=1e-6)
    assert len(parsed.get_joints_names()) == 15
    for segment, channels in joint_channels().items():
        values = np.radians(np.array(parsed.frames_joint_channels(segment, [c for c, _, _ in channels]), dtype=float))
        for k, (_, motor, sign) in enumerate(channels):
            want = expected[:, MOTOR_NAMES.index(motor)] if motor else 0.0  # a padding channel is 0
            np.testing.assert_allclose(sign * values[:, k] if motor else values[:, k], want, atol=1e-4)


def test_bvh_exact_channels_has_one_per_hinge_and_two_per_hinge_2(tmp_path: Path) -> None:
    from bvh import Bvh

    e = export_gait(BESTS["cma bank"], "bvh", tmp_path / "exact.bvh", bvh_exact_channels=True)
    parsed = Bvh(e.path.read_text())
    assert len(parsed.joint_channels("left_forearm")) == 1 and len(parsed.joint_channels("chest")) == 2
    assert len(parsed.joint_channels("pelvis")) == 6
    first = parsed.frames_joint_channels("left_thigh", ["Xrotation", "Zrotation"])[0]
    angles = e.motion.joint_angles[0]
    signs = __import__("optimizers.common.gaits.bvh_export", fromlist=["channel_signs"]).channel_signs()
    for value, motor in zip(first, ("left_hip_flexion", "left_hip_abduction")):
        assert abs(math.radians(float(value)) * signs[motor] - angles[MOTOR_NAMES.index(motor)]) < 1e-4


def test_blender_imports_both_formats_as_we_wrote_them(exports: dict, tmp_path: Path) -> None:
    missing = _blender_missing()
    if missing:
        pytest.skip(missing)
    for fmt in ("bvh", "glb", "gltf"):
        e = exports["open-loop graph", "pybullet", fmt]
        seen = blender(e.path, 60)
        assert seen["frames"] == e.motion.frames and seen["joints"] == 15, fmt
        # Blender's Z-up world from our Y-up file: (x, y, z) -> (x, -z, y); ours from the simulation's (y, z, x)
        sim = e.motion.root_position
        expected = np.stack([sim[:, 1], -sim[:, 0], sim[:, 2]], axis=1)
        np.testing.assert_allclose(np.array(seen["root"]), expected, atol=1e-4, err_msg=fmt)


def test_in_place_takes_the_travel_out(exports: dict, tmp_path: Path) -> None:
    kept = exports["open-loop graph", "pybullet", "glb"]
    e = export_gait(BESTS["open-loop graph"], "glb", tmp_path / "in_place.glb", in_place=True)
    assert np.allclose(kept.motion.root_position[0, :2], 0) and np.allclose(e.motion.root_position[0, :2], 0)
    travel = np.linalg.norm(kept.motion.root_position[-1, :2])
    assert travel > 0.2  # a second of crawling
    assert np.linalg.norm(e.motion.root_position[-1, :2]) < travel / 10
    np.testing.assert_allclose(e.motion.joint_angles, kept.motion.joint_angles)
    np.testing.assert_allclose(e.motion.root_position[:, 2], kept.motion.root_position[:, 2])


def test_fps_resamples_the_clip(tmp_path: Path) -> None:
    e = export_gait(BESTS["cma bank"], "bvh", tmp_path / "g.bvh", fps=30)
    assert e.motion.fps == 30 and e.motion.frames == round(e.loop.frames / 2)
    assert "Frame Time: 0.03333333" in (tmp_path / "g.bvh").read_text()
    fast = export_gait(BESTS["cma bank"], "glb", tmp_path / "g.glb", fps=120)
    assert fast.motion.frames == 2 * e.loop.frames  # the loop's whole span, up to where the next begins
    np.testing.assert_allclose(fast.motion.joint_angles[::4], e.motion.joint_angles, atol=1e-9)


def _sine_motion(fps: float, seconds: float, hz: float, noise: float = 0.0) -> Motion:
    t = np.arange(int(seconds * fps) + 1) / fps
    rng = np.random.default_rng(0)
    angles = 0.5 * np.sin(2 * np.pi * hz * t[:, None] + np.arange(20)) + noise * rng.standard_normal((len(t), 20))
    positions = np.stack([0.3 * t, 0 * t, 0.2 + 0 * t], axis=1)
    quats = np.tile([0.0, 0.0, 0.0, 1.0], (len(t), 1))
    return Motion(fps, positions, quats, angles)


def test_loop_rule_cuts_whole_cycles_after_start_up_where_the_seam_is_smallest() -> None:
    loop = cut_loop(_sine_motion(60, 20, 1.0), 1.0, "test", start_time_s=2.0)
    assert loop.repeats and loop.cycles == 1 and loop.frames == 60 and loop.first >= 120
    assert loop.seam.score_rad < 1e-9
    loop = cut_loop(_sine_motion(60, 20, 0.5), 0.5, "test", start_time_s=2.0)
    assert loop.frames == 120
    noisy = cut_loop(_sine_motion(60, 20, 1.0, noise=1.0), 1.0, "test", start_time_s=2.0)
    assert not noisy.repeats and noisy.frames == 1201 and "does not repeat" in noisy.note


def test_in_place_is_at_the_origin_at_both_ends() -> None:
    m = remove_root_motion(_sine_motion(60, 1, 1.0))
    assert np.allclose(m.root_position[[0, -1], :2], 0) and np.allclose(m.root_position[:, 2], 0.2)


def test_base_frequency_comes_from_the_controller_where_it_has_one() -> None:
    graph, _ = load_controller(BESTS["open-loop graph"])
    assert base_frequency_hz(graph)[0] == graph.constraints.frequency_base_hz
    bank, _ = load_controller(BESTS["cma bank"])
    assert base_frequency_hz(bank)[0] == 1.0

    class Graph:
        frequencies_hz = np.array([2.0, 3.0, 0.0])
    assert base_frequency_hz(Graph())[0] == 1.0
    Graph.frequencies_hz = np.array([1.37, 2.1])
    assert base_frequency_hz(Graph())[0] == DEFAULT_BASE_HZ
    assert base_frequency_hz(object())[0] == DEFAULT_BASE_HZ


def _one_line_error(capsys: pytest.CaptureFixture, argv: list[str]) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("humanoid-crawl: error: "), err
    return err[0]


def test_bad_input_is_one_line_and_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    best = str(BESTS["cma bank"])
    assert "--fps" in _one_line_error(capsys, ["export", best, "--format", "glb", "--out", str(tmp_path / "a.glb"),
                                               "--fps", "0"])
    assert "does not exist" in _one_line_error(capsys, ["export", best, "--format", "glb", "--out",
                                                        str(tmp_path / "missing" / "a.glb")])
    assert ".bvh" in _one_line_error(capsys, ["export", best, "--format", "bvh", "--out", str(tmp_path / "a.glb")])
    doc = json.loads(BESTS["cma bank"].read_text())
    doc["controller"]["edges"][0]["target"] = "left_tail_flexion"
    alien = tmp_path / "alien.json"
    alien.write_text(json.dumps(doc))
    assert "left_tail_flexion" in _one_line_error(capsys, ["export", str(alien), "--format", "glb", "--out",
                                                           str(tmp_path / "a.glb")])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["alien.json"]


def test_a_failed_write_leaves_no_half_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from optimizers.common.gaits import export

    def fail(*args: object) -> bytes:
        raise RuntimeError("encoder failed")
    monkeypatch.setattr(export, "encode", fail)
    with pytest.raises(RuntimeError):
        export_gait(BESTS["cma bank"], "glb", tmp_path / "a.glb")
    assert list(tmp_path.iterdir()) == []


def test_the_bench_times_an_export_of_a_20_s_gait_in_every_format() -> None:
    from optimizers.common.running.benchmark import export_rates

    rates = export_rates(repeats=1)
    assert {"export --format bvh", "export --format gltf", "export --format glb", "the trial alone"} <= set(rates)
    assert all(0 < seconds < 60 for seconds in rates.values())


def test_one_command_writes_a_glb_and_a_bvh_from_one_trial(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    glb, bvh = tmp_path / "best_gait.glb", tmp_path / "best_gait.bvh"
    assert main(["export", str(BESTS["cma bank"]), "--out", str(glb), "--out", str(bvh)]) == 0
    assert f"wrote {glb} and {bvh}" in capsys.readouterr().out
    assert glb.read_bytes()[:4] == b"glTF" and bvh.read_text().startswith("HIERARCHY")
    assert "--format" in _one_line_error(capsys, ["export", str(BESTS["cma bank"]), "--out", str(tmp_path / "a.fbx")])
