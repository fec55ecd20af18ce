"""Optimisers by name: built-ins, collisions, and third-party plugins through entry points."""

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from conftest import EXAMPLES
from optimizers import registry


def test_builtins_are_listed():
    assert {"ga", "cma", "ppo"} <= set(registry.available())


def test_unknown_name_lists_the_available_ones():
    with pytest.raises(ValueError, match=r"unknown optimizer 'nope'; available: .*cma.*ga.*ppo"):
        registry.get("nope")


def test_register_refuses_a_taken_name():
    from custom_optimizer import RandomSearch

    class Other(RandomSearch):
        pass

    with pytest.raises(ValueError, match="'random_search' is already taken"):
        registry.register("random_search")(Other)
    with pytest.raises(ValueError, match="'ga' is already taken"):
        registry.register("ga")(Other)


def _fake_distribution(site: Path, dist: str, entry_points: str) -> None:
    """A real installed distribution's metadata (what pip writes), found by importlib.metadata."""
    info = site / f"{dist}-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[humanoid_crawl.optimizers]\n" + entry_points)


def _python(code: str, *paths: Path) -> subprocess.CompletedProcess:
    env_path = ":".join(str(p) for p in paths)
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          env={"PYTHONPATH": env_path, "PATH": "/usr/bin:/bin"})


def test_entry_point_plugin_is_found_by_name_and_loaded_only_when_named(tmp_path):
    _fake_distribution(tmp_path, "my_plugin", "random_search = custom_optimizer:RandomSearch\n"
                                              "broken = no_such_module:Nothing\n")
    out = _python("""
        import sys
        from optimizers import registry
        names = registry.available()
        assert "random_search" in names and "broken" in names, names
        assert "custom_optimizer" not in sys.modules      # not imported by listing names
        cls = registry.get("random_search")                # imported now, by name
        assert cls.__name__ == "RandomSearch" and "custom_optimizer" in sys.modules
        registry.get("ga")                                 # a broken plugin does not break others
        try:
            registry.get("broken")
        except ImportError as e:
            print("broken:", e)
        print("ok")
    """, tmp_path, EXAMPLES)
    assert out.returncode == 0, out.stderr
    assert "ok" in out.stdout and "no_such_module" in out.stdout


def test_entry_point_name_collision_is_a_clear_error(tmp_path):
    _fake_distribution(tmp_path, "plugin_a", "fast = custom_optimizer:RandomSearch\n")
    _fake_distribution(tmp_path, "plugin_b", "fast = other_package.module:Fast\n")
    _fake_distribution(tmp_path, "plugin_c", "ga = custom_optimizer:RandomSearch\n")
    out = _python("""
        from optimizers import registry
        try:
            registry.available()
        except ValueError as e:
            print(e)
    """, tmp_path, EXAMPLES)
    assert "claimed twice" in out.stdout, out.stderr


def test_entry_point_plugin_runs_through_the_cli(tmp_path):
    _fake_distribution(tmp_path, "my_plugin", "random_search = custom_optimizer:RandomSearch\n")
    out = _python("""
        import sys
        from optimizers.cli import main
        sys.exit(main(["run", "random_search", "--budget", "20", "--episode-seconds", "1",
                       "--evaluator", "serial", "--no-progress", "--option", "batch_size=4",
                       "--out", "%s"]))
    """ % (tmp_path / "run"), tmp_path, EXAMPLES)
    assert out.returncode == 0, out.stderr
    assert "random_search seed 0: best" in out.stdout
    assert (tmp_path / "run" / "best.json").exists()
