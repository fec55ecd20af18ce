"""Optimisers by name: built-ins, plugins through entry points, and a broken plugin breaking only itself."""

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from conftest import EXAMPLES, PLUGIN_SITE, fake_distribution
from optimizers import registry
from optimizers.common import PluginError

TESTS = Path(__file__).resolve().parent


def test_builtins_and_the_installed_example_are_listed():
    assert {"ga", "cma", "ppo", "random_search"} <= set(registry.available())
    assert registry.entries()["random_search"].origin == "entry point of humanoid_crawl_example_plugin"


def test_unknown_name_lists_the_available_ones():
    with pytest.raises(ValueError, match=r"unknown optimizer 'nope'; available: .*cma.*ga.*ppo"):
        registry.get("nope")


def test_register_refuses_a_taken_name_and_lasts_only_its_block():
    from custom_optimizer import RandomSearch

    class Other(RandomSearch):
        pass

    with pytest.raises(ValueError, match="'random_search' is already taken"):
        registry.register("random_search")(Other)
    with pytest.raises(ValueError, match="'ga' is already taken"):
        registry.register("ga")(Other)
    with registry.registered("other_search", Other):
        assert registry.get("other_search") is Other
    assert "other_search" not in registry.available()


def test_register_refuses_an_invalid_class():
    from custom_optimizer import RandomSearch

    class OldStyle(RandomSearch):
        def ask(self):  # the base class's ask checks the batch: plugins write _ask
            return []

    with pytest.raises(PluginError, match="overrides ask\\(\\)/tell\\(\\): write _ask\\(\\)/_tell\\(\\)"):
        registry.register("old_style")(OldStyle)


def _python(code: str, *paths: Path, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, cwd=cwd,
                          env={"PYTHONPATH": ":".join(str(p) for p in paths), "PATH": "/usr/bin:/bin"})


BROKEN_MODULE = '''
from optimizers import AskTellOptimizer


class NoDescription(AskTellOptimizer):
    def _ask(self):
        return []

    def _tell(self, controllers, fitness):
        return None
'''


@pytest.fixture
def broken_site(tmp_path):
    """Installed plugins, each broken in its own way, beside the working example."""
    (tmp_path / "broken_plugin.py").write_text(BROKEN_MODULE)
    fake_distribution(tmp_path, "plugin_a", "missing_module = no_such_module:Nothing\n"
                                            "no_description = broken_plugin:NoDescription\n"
                                            "twice = custom_optimizer:RandomSearch\n")
    fake_distribution(tmp_path, "plugin_b", "twice = other_package.module:Fast\nga = other_package.module:Fast\n")
    return tmp_path


def test_a_broken_plugin_breaks_only_itself(broken_site):
    out = _python("""
        import sys
        from optimizers import registry
        from optimizers.common import PluginError
        names = registry.available()                       # listing names imports nothing and never fails
        assert {"missing_module", "no_description", "twice", "ga", "random_search"} <= set(names), names
        assert "custom_optimizer" not in sys.modules
        assert registry.get("random_search").__name__ == "RandomSearch"   # imported now, by name
        for name in ("missing_module", "no_description", "twice"):
            try:
                registry.get(name)
            except PluginError as e:
                print(name, "->", e)
        assert registry.get("ga").__module__ == "optimizers.oscillator_ga.optimizer"  # the built-in stays
        print("ok")
    """, broken_site, PLUGIN_SITE, EXAMPLES)
    assert out.returncode == 0, out.stderr
    lines = dict(line.split(" -> ", 1) for line in out.stdout.splitlines() if " -> " in line)
    assert "cannot be imported: ModuleNotFoundError: No module named 'no_such_module'" in lines["missing_module"]
    assert "has no `description`" in lines["no_description"] and "has no `Config`" in lines["no_description"]
    assert "claimed twice" in lines["twice"] and "other_package.module:Fast" in lines["twice"]
    assert out.stdout.strip().endswith("ok")


def test_list_shows_a_broken_plugin_inline_and_the_others_run(broken_site, tmp_path):
    cli = [sys.executable, "-m", "optimizers.common.cli"]
    env = {"PYTHONPATH": ":".join(map(str, (broken_site, PLUGIN_SITE, EXAMPLES))), "PATH": "/usr/bin:/bin"}
    out = subprocess.run(cli + ["list"], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    rows = {line.split()[0]: line for line in out.stdout.splitlines()}
    assert "BROKEN: optimizer 'missing_module'" in rows["missing_module"]
    assert "BROKEN: optimizer name 'twice' is claimed twice" in rows["twice"]
    assert "Random search over 1 Hz sine gaits" in rows["random_search"]
    assert "also claimed by other_package.module:Fast (entry point of plugin_b): ignored" in rows["ga"]
    out = subprocess.run(cli + ["run", "random_search", "--budget", "8", "--episode-seconds", "2", "--env-kw", "start_time=0.5", "--evaluator",
                                "serial", "--no-progress", "--option", "batch_size=4", "--out", str(tmp_path / "r")],
                         capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    out = subprocess.run(cli + ["run", "twice", "--budget", "8"], capture_output=True, text=True, env=env)
    assert out.returncode == 2 and out.stderr.count("\n") == 1 and "claimed twice" in out.stderr


def test_the_conformance_test_collects_every_other_plugin(broken_site):
    out = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider",
                          str(TESTS / "test_conformance.py")], capture_output=True, text=True, cwd=TESTS.parent,
                         env={"PYTHONPATH": str(broken_site), "PATH": "/usr/bin:/bin"})
    assert out.returncode == 0, out.stdout + out.stderr
    assert "test_optimizer_conforms[ga]" in out.stdout and "test_optimizer_conforms[missing_module]" in out.stdout
