"""A plugin in its own package, installed by pip as a user installs it, with a controller kind of
its own: it lists, compares beside a built-in on the smoke budget, and replays in a fresh shell."""

import json
import os
import shutil
import subprocess
import sys

import pytest

from conftest import EXAMPLES


@pytest.mark.slow
def test_an_installed_plugin_package_lists_runs_compares_and_replays(tmp_path):
    site, source = tmp_path / "site", tmp_path / "plugin_package"
    shutil.copytree(EXAMPLES / "plugin_package", source, ignore=shutil.ignore_patterns("build", "*.egg-info"))
    pip = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
                          "--no-index", "--target", str(site), str(source)],
                         capture_output=True, text=True)
    assert pip.returncode == 0, pip.stderr
    env = {"PATH": os.environ["PATH"], "PYTHONPATH": str(site)}  # a fresh shell: only the installed plugin

    def cli(*args):
        return subprocess.run([sys.executable, "-m", "optimizers.common.cli", *args], capture_output=True,
                              text=True, env=env, cwd=tmp_path)

    out = cli("list")
    assert out.returncode == 0 and "sine_es  (1 + lambda) evolution strategy" in out.stdout, out.stdout + out.stderr
    assert "(entry point of humanoid-crawl-sine-es)" in out.stdout
    out = cli("compare", "sine_es", "cma", "--budget", "smoke", "--seeds", "1", "--out", "cmp", "--no-progress")
    assert out.returncode == 0, out.stderr  # it runs beside a built-in
    assert "| sine_es | 1 (0) |" in out.stdout and "| cma | 1 (0) |" in out.stdout
    best = json.loads((tmp_path / "cmp" / "sine_es-seed0" / "best.json").read_text())
    assert best["kind"] == "sine_es_gait"
    assert best["optimizer"] == {"name": "sine_es", "entry_point": "sine_plugin:SineES"}
    out = cli("replay", "cmp/sine_es-seed0/best.json", "--strip", "strip.png", "--strip-frames", "2")
    assert out.returncode == 0, out.stderr
    assert f"distance {best['result']['distance']:.3f} m" in out.stdout
    # uninstalled, the same file says what is missing, in one line
    env["PYTHONPATH"] = ""
    out = cli("replay", "cmp/sine_es-seed0/best.json", "--strip", "strip.png")
    assert out.returncode == 2 and out.stderr.count("\n") == 1
    assert "made by optimizer 'sine_es' ('sine_plugin:SineES'), which is not installed here" in out.stderr
