"""Gymnasium's conventions, checked here for HumanoidCrawl-v0 (what Gymnasium's generic env tests
check, written for this env): the env checker with its render check, seeded determinism by
data equivalence, pickling, every render mode (the GUI for real, under a virtual display),
reset after close, and ``dt`` against one step's simulated time."""

from __future__ import annotations

import os
import pickle
import shutil
import signal
import subprocess
import sys
import textwrap
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence

from humanoid_crawl_env import ENV_ID


def _trajectory(env: gym.Env, seed: int, steps: int = 40) -> list:
    """Everything reset and step return, for seeded actions drawn from the action space."""
    env.action_space.seed(seed)
    out = [env.reset(seed=seed)]
    for _ in range(steps):
        out.append(env.step(env.action_space.sample()))
    return out


@pytest.mark.parametrize("control_hz", [30, 60, 120, 240])
def test_dt_is_one_steps_simulated_time_and_render_fps_agrees(control_hz):
    env = gym.make(ENV_ID, control_hz=control_hz, render_mode="rgb_array")
    env.reset(seed=0)
    info = env.step(env.action_space.sample())[4]
    base = env.unwrapped
    assert info["time"] == pytest.approx(base.dt, abs=1e-12) and base.dt == pytest.approx(1 / control_hz)
    assert base.physics_dt == 1 / 240 and base.frame_skip * base.physics_dt == pytest.approx(base.dt)
    assert env.metadata["render_fps"] == pytest.approx(1 / base.dt)
    env.close()


def test_seeded_resets_and_steps_are_data_equivalent_and_seeds_differ():
    noisy = {"reset_noise_scale": 1e-2}  # so that the seed reaches the state
    a, b, c = (gym.make(ENV_ID, **noisy) for _ in range(3))
    try:
        assert data_equivalence(_trajectory(a, 3), _trajectory(b, 3))
        assert not data_equivalence(_trajectory(a, 3), _trajectory(c, 4))
    finally:
        for env in (a, b, c):
            env.close()


def test_reset_after_close_reconnects_and_step_after_close_says_reset():
    env = gym.make(ENV_ID)
    before = _trajectory(env, 1, 10)
    env.close()
    with pytest.raises(RuntimeError, match=r"step\(\) after close\(\): call reset\(\) first"):
        env.unwrapped.step(np.zeros(20))
    assert data_equivalence(_trajectory(env, 1, 10), before)  # reset reconnected: the same env again
    env.close()
    env.close()


def test_pickled_env_continues_identically():
    env = gym.make(ENV_ID)
    clone = pickle.loads(pickle.dumps(env))
    try:
        assert data_equivalence(_trajectory(env, 2, 20), _trajectory(clone, 2, 20))
    finally:
        env.close()
        clone.close()


def test_without_a_display_check_env_stops_at_the_gui_with_the_clear_error(monkeypatch):
    """The qualification the README states: without a display, check_env's loop over the
    render modes reaches ``human`` and gets the env's one-line reason (with one, it passes:
    the test under xvfb below)."""
    from gymnasium.utils.env_checker import check_env

    monkeypatch.delenv("DISPLAY", raising=False)
    if sys.platform in ("darwin", "win32"):
        pytest.skip("a display is always there")
    env = gym.make(ENV_ID, render_mode="rgb_array")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(RuntimeError, match="needs a display"):
            check_env(env.unwrapped)
        check_env(env.unwrapped, skip_render_check=True)  # everything else passes
    env.close()


XVFB = shutil.which("xvfb-run")
GUI_SCRIPT = textwrap.dedent("""
    import warnings
    import gymnasium as gym
    import numpy as np
    from gymnasium.utils.env_checker import check_env
    import humanoid_crawl_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    human = gym.make("HumanoidCrawl-v0", render_mode="human")
    assert human.unwrapped._has_window
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(human.unwrapped)          # makes a second human env (and an rgb_array one) while this one is open
    assert any("one GUI window per process" in str(w.message) for w in caught)
    human.reset(seed=0)
    for _ in range(5):
        human.step(np.zeros(20))
    assert human.render() is None
    second = gym.make("HumanoidCrawl-v0", render_mode="human")
    assert not second.unwrapped._has_window   # the window is taken: the second runs without one
    second.close()
    human.close()
    third = gym.make("HumanoidCrawl-v0", render_mode="human")
    assert third.unwrapped._has_window        # the window is free again
    third.reset(seed=0)
    third.close()
    third.reset(seed=0)                       # reset after close reconnects, the window too
    assert third.unwrapped._has_window
    third.close()
    for mode in (None, "rgb_array"):
        env = gym.make("HumanoidCrawl-v0", render_mode=mode)
        check_env(env.unwrapped)            # every render mode, the GUI included, with a display
        env.close()
    sb3_check_env(HumanoidCrawlEnv := humanoid_crawl_env.HumanoidCrawlEnv(render_mode="human"), warn=True)
    HumanoidCrawlEnv.close()
    print("GUI OK")
""")


@pytest.mark.slow
@pytest.mark.skipif(XVFB is None, reason="xvfb-run is missing (apt-get install xvfb): the PyBullet GUI needs a display")
def test_the_gui_opens_and_check_env_passes_for_every_render_mode_under_xvfb(tmp_path):
    # -noreset: by default an X server resets when its last client leaves, and a window opened
    # during the reset fails ("cannot connect to X server"), which PyBullet's window thread
    # answers by exiting while the main thread waits for it: a hang. The script closes its only
    # window and opens another, so without -noreset it raced the reset (seen once in CI).
    # Its own session, so a timeout kills Xvfb and the script too, not xvfb-run alone.
    run = subprocess.Popen([XVFB, "-a", "-s", "-screen 0 1024x768x24 -noreset", sys.executable, "-c", GUI_SCRIPT],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
                           start_new_session=True)
    try:
        stdout, stderr = run.communicate(timeout=240)
    except subprocess.TimeoutExpired:
        os.killpg(run.pid, signal.SIGKILL)
        stdout, stderr = run.communicate()
        pytest.fail("the GUI script hung for 240 s under xvfb-run:\n" + stdout[-3000:] + stderr[-3000:])
    assert run.returncode == 0 and "GUI OK" in stdout, stdout[-3000:] + stderr[-3000:]


def test_a_reset_with_the_window_draws_again_after_building_the_world(monkeypatch):
    """The GUI's drawing is off while a reset builds the world (fast) and on again after it,
    also when building fails. (Run on a DIRECT client posing as the window holder: the calls
    are recorded, not drawn.)"""
    import pybullet as p

    import humanoid_crawl_env.env as env_module

    env = env_module.HumanoidCrawlEnv()
    calls = []
    monkeypatch.setattr(env_module.p, "configureDebugVisualizer",
                        lambda flag, value, **kw: calls.append((flag, value)))
    env._has_window = True
    env.reset(seed=0)
    assert calls == [(p.COV_ENABLE_RENDERING, 0), (p.COV_ENABLE_RENDERING, 1)]
    calls.clear()
    monkeypatch.setattr(env_module, "build_ground", lambda *a, **k: (_ for _ in ()).throw(RuntimeError("boom")))
    with pytest.raises(RuntimeError, match="boom"):
        env.reset(seed=0)
    assert calls == [(p.COV_ENABLE_RENDERING, 0), (p.COV_ENABLE_RENDERING, 1)]
    env._has_window = False
    env.close()
