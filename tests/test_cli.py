"""The humanoid-crawl command line: what a newcomer types, and one clear line for bad input."""

import json
import shutil
import subprocess
import sys

import imageio.v2 as imageio
import pytest

from conftest import EXAMPLES

CLI = [sys.executable, "-c", "import sys; sys.path.insert(0, %r); import custom_optimizer; "
       "from optimizers.cli import main; sys.exit(main())" % str(EXAMPLES)]


def cli(*args, cwd=None):
    return subprocess.run(CLI + list(args), capture_output=True, text=True, cwd=cwd)


def test_help_names_every_command():
    out = cli("--help")
    assert out.returncode == 0
    for command in ("list", "run", "compare", "replay", "plot", "bench"):
        assert command in out.stdout


def test_list_shows_optimizers_with_descriptions():
    out = cli("list")
    assert out.returncode == 0, out.stderr
    assert "random_search  Random search over 1 Hz sine gaits" in out.stdout
    for name in ("ga", "cma", "ppo"):
        assert f"\n{name} " in "\n" + out.stdout


@pytest.mark.parametrize("args, message", [
    (["run", "nope"], "unknown optimizer 'nope'; available:"),
    (["run", "random_search", "--budget", "-5"], "budget must be a positive number"),
    (["run", "random_search", "--budget", "lots"], "budget must be one of ['paper', 'quick', 'smoke']"),
    (["run", "random_search", "--option", "batch=3"], "unknown option(s) ['batch']"),
    (["replay", "missing.json"], "controller file not found: missing.json"),
    (["compare"], "name at least one optimizer"),
    (["run", "random_search", "--config", "missing.toml"], "config file not found"),
    (["run", "random_search", "--env-kw", "frictio=0.5"], "bad environment keywords {'frictio': 0.5}"),
    (["run", "ga", "--budget", "smoke"], "too small for one generation of 100 trials"),
    (["run", "ga:distance", "--fitness", "efficiency"], "ga:distance is meant for fitness 'distance'"),
    (["run", "random_search", "--episode-seconds", "0.01"], "whole number of control steps"),
])
def test_bad_values_give_one_clear_line(tmp_path, args, message):
    out = cli(*args, cwd=tmp_path)
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [f"humanoid-crawl: error: {out.stderr.split('error: ', 1)[1].strip()}"]
    assert message in out.stderr
    assert "Traceback" not in out.stderr


def test_a_refused_run_leaves_its_folder_free(tmp_path):
    assert cli("run", "ga", "--budget", "smoke", "--out", "r", cwd=tmp_path).returncode == 2
    assert not (tmp_path / "r" / "run.json").exists()


def test_corrupt_controller_file_is_one_clear_line(tmp_path):
    (tmp_path / "best.json").write_text("{not json")
    out = cli("replay", str(tmp_path / "best.json"), "--gif", str(tmp_path / "g.gif"))
    assert out.returncode == 2 and "is not valid JSON" in out.stderr and "Traceback" not in out.stderr


def test_run_from_toml_then_replay_to_gif_and_mp4_then_plot(tmp_path):
    (tmp_path / "run.toml").write_text(
        'budget = 8\nepisode_seconds = 2.0\nevaluator = "serial"\nseed = 4\n'
        '[env_kwargs]\nstart_time = 0.5\n[options.random_search]\nbatch_size = 4\n')
    out = cli("run", "random_search", "--config", str(tmp_path / "run.toml"), "--out", str(tmp_path / "r"),
              "--no-progress")
    assert out.returncode == 0, out.stderr
    spec = json.loads((tmp_path / "r" / "run.json").read_text())
    assert spec["seed"] == 4 and spec["config"]["batch_size"] == 4
    assert spec["problem"]["env_kwargs"] == {"start_time": 0.5}
    best = json.loads((tmp_path / "r" / "best.json").read_text())
    out = cli("replay", str(tmp_path / "r" / "best.json"), "--gif", str(tmp_path / "gait.gif"))
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "gait.gif").read_bytes()[:6] == b"GIF89a"
    assert f"distance {best['result']['distance']:.3f} m" in out.stdout  # replays to what was found
    out = cli("replay", str(tmp_path / "r" / "best.json"), "--mp4", str(tmp_path / "gait.mp4"))
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "gait.mp4").stat().st_size > 1000
    out = cli("replay", str(tmp_path / "r" / "best.json"), "--strip", str(tmp_path / "strip.png"),
              "--strip-frames", "4")
    assert out.returncode == 0, out.stderr
    strip = imageio.imread(tmp_path / "strip.png")
    assert strip.shape[1] == 4 * 320 and strip.shape[0] == 240  # four 320 x 240 frames side by side
    assert cli("replay", str(tmp_path / "r" / "best.json"), "--strip", str(tmp_path / "s.gif")).returncode == 2
    out = cli("plot", str(tmp_path / "r"), "--out", str(tmp_path / "c.png"))
    assert out.returncode == 0 and (tmp_path / "c.png").read_bytes()[:4] == b"\x89PNG"


def test_compare_exits_nonzero_and_names_failed_runs(tmp_path):
    conftest_dir = str(EXAMPLES.parent / "tests")
    code = CLI[2].replace("import custom_optimizer;", "import custom_optimizer; sys.path.insert(0, %r); "
                          "import test_harness;" % conftest_dir)
    out = subprocess.run([sys.executable, "-c", code, "compare", "random_search", "failing_search",
                          "--seeds", "1", "--budget", "16", "--episode-seconds", "2", "--evaluator", "serial",
                          "--option", "random_search.batch_size=4", "--option", "failing_search.batch_size=4",
                          "--out", str(tmp_path), "--no-progress"], capture_output=True, text=True)
    assert out.returncode == 1, out.stderr
    assert "1 run(s) failed: failing_search-seed0" in out.stderr
    assert "| random_search |" in out.stdout


def test_installed_console_script_exists():
    assert shutil.which("humanoid-crawl", path=str(EXAMPLES.parent / ".venv" / "bin")) or \
        shutil.which("humanoid-crawl")
