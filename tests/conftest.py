import numpy as np
import pytest

from humanoid_crawl_env import HumanoidCrawlEnv


@pytest.fixture
def env():
    e = HumanoidCrawlEnv()
    yield e
    e.close()


def periodic_action(t: int, control_hz: int = 60) -> np.ndarray:
    """A fixed 1 Hz torque pattern, different phase per motor."""
    return (0.6 * np.sin(2 * np.pi * t / control_hz + np.arange(20))).astype(np.float32)


def rollout(env, steps: int, seed: int = 0):
    """Run ``periodic_action`` for ``steps``; return stacked observations, rewards and infos."""
    obs, info = env.reset(seed=seed)
    observations, rewards, infos = [obs], [], [info]
    for t in range(steps):
        obs, reward, terminated, truncated, info = env.step(periodic_action(t))
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
    return np.array(observations), np.array(rewards), infos


# -- harness fixtures ------------------------------------------------------------------------------
import atexit  # noqa: E402
import os  # noqa: E402
import shutil  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def fake_distribution(site: Path, dist: str, entry_points: str) -> None:
    """A real installed distribution's metadata (what pip writes), found by importlib.metadata."""
    info = site / f"{dist}-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text("[humanoid_crawl.optimizers]\n" + entry_points)


# The example plugin is installed for the test session as a user would install it: through an
# entry point of a distribution on the path (here and in every process the tests start), not
# registered at import.
PLUGIN_SITE = Path(tempfile.mkdtemp(prefix="humanoid-crawl-test-plugins-"))
atexit.register(shutil.rmtree, PLUGIN_SITE, ignore_errors=True)
fake_distribution(PLUGIN_SITE, "humanoid_crawl_example_plugin", "random_search = custom_optimizer:RandomSearch\n")
for _path in (str(EXAMPLES), str(PLUGIN_SITE)):
    if _path not in sys.path:
        sys.path.insert(0, _path)
# Checkpoints are signed with the user's key: the tests (and every process they start) use one of their own.
os.environ["HUMANOID_CRAWL_KEY_FILE"] = str(PLUGIN_SITE / "checkpoint.key")
os.environ["PYTHONPATH"] = os.pathsep.join([str(PLUGIN_SITE), str(EXAMPLES)]
                                           + ([os.environ["PYTHONPATH"]] if os.environ.get("PYTHONPATH") else []))


@pytest.fixture
def tiny_problem():
    """A 2 s trial whose start point is taken at 0.5 s: small enough for many trials in a test."""
    from optimizers import Problem

    return Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5})


# -- set-up shared by the test workers -------------------------------------------------------------
def built_once(tmp_path_factory: pytest.TempPathFactory, name: str, build) -> Path:
    """A folder that ``build(folder)`` fills, built once for the whole test session however many
    pytest-xdist workers ask for it (pytest-xdist's documented pattern: the first worker builds it
    under a ``filelock.FileLock`` in the directory the workers' temporary directories share, the
    others wait and reuse it). It is built where it stays (the files it holds may record their
    paths) and marked complete after, so a build that failed is built again by the next worker
    that asks. Treat it as read-only: a test that writes into it copies it first
    (``shutil.copytree``)."""
    from filelock import FileLock

    if os.environ.get("PYTEST_XDIST_WORKER") is None:  # one process: its own session directory
        done = tmp_path_factory.mktemp(name) / "built"
        build(done)
        return done
    shared = tmp_path_factory.getbasetemp().parent  # one per session, shared by its workers
    done, complete = shared / f"built-{name}", shared / f"built-{name}.complete"
    with FileLock(str(shared / f"built-{name}.lock")):
        if not complete.exists():
            shutil.rmtree(done, ignore_errors=True)
            build(done)
            complete.touch()
    return done
