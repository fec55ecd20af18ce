"""Physics that never explodes (issue 52): the action space's extremes, at the paper's 50 N·m, for
20 s, in both engines, and not one episode diverges.

Three patterns, 20 seeds each, every action at -1 or +1:

- ``bang_bang``: every motor at +1 or -1, drawn afresh at every control step (60 Hz);
- ``alternating``: every motor flips sign at every control step;
- ``held``: every motor held at one sign for the whole episode.

For ``alternating`` and ``held``, seed 0 drives every motor with the same sign (``alternating``
starts at +1, ``held`` is all motors at +1); seeds 1 to 19 draw each motor's sign from the
seed, so that the arms and legs also work against each other.

Diverged, checked after every simulated second: the env's own flag (``info["diverged"]``,
:mod:`humanoid_crawl_env.divergence`), or, checked here independently of it, the state is not finite (``terminated``, or a
NaN or infinity in the observation), or the whole-body centre of mass is more than
:data:`PLANAR_BOUND` from the start or :data:`HEIGHT_BOUND` high (the body does not crawl 100 m
in 20 s, nor jump 10 m), or, in MuJoCo, any of MuJoCo's warning counters is non-zero (its
"Nan, Inf or huge value in QACC" and the like, ``mjData.warning``). The open-loop ``play`` path
runs the first 59 steps of each second (bit for bit the states of :meth:`step`, its docstring
says), and a ``step`` the last, for the observation.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

from humanoid_crawl_env import ENV_ID
from humanoid_crawl_env.body import NUM_MOTORS

SEEDS = range(20)
EPISODE_SECONDS = 20
CONTROL_HZ = 60
PLANAR_BOUND = 100.0
"""m: farther from the origin than the body can crawl, roll or be thrown in 20 s."""
HEIGHT_BOUND = 10.0
"""m: higher than the body can be thrown (the 100 N·m flail reached 4.6 m)."""
PATTERNS = ("bang_bang", "alternating", "held")


def stress_actions(pattern: str, seed: int, steps: int = EPISODE_SECONDS * CONTROL_HZ) -> np.ndarray:
    """(steps, 20) actions of ``pattern`` (see the module docstring), each -1.0 or +1.0."""
    rng = np.random.default_rng(seed)
    if pattern == "bang_bang":
        return rng.choice([-1.0, 1.0], size=(steps, NUM_MOTORS))
    signs = np.ones(NUM_MOTORS) if seed == 0 else rng.choice([-1.0, 1.0], size=NUM_MOTORS)
    if pattern == "alternating":
        return np.where(np.arange(steps)[:, None] % 2 == 0, signs, -signs)
    if pattern == "held":
        return np.tile(signs, (steps, 1))
    raise ValueError(f"pattern must be one of {PATTERNS}; got {pattern!r}")


def _mujoco_warnings(env: gym.Env) -> list[str]:
    """The MuJoCo warnings raised since reset, by name (none for PyBullet)."""
    data = getattr(env.unwrapped, "_data", None)
    if data is None:
        return []
    import mujoco

    return [mujoco.mjtWarning(i).name for i in range(mujoco.mjtWarning.mjNWARNING) if data.warning[i].number > 0]


def divergence(env: gym.Env, actions: np.ndarray, seed: int) -> str | None:
    """Why the episode of ``actions`` from ``env.reset(seed=seed)`` diverged, or None."""
    env.reset(seed=seed)
    base = env.unwrapped
    for start in range(0, len(actions), CONTROL_HZ):
        second = actions[start:start + CONTROL_HZ]
        terminated, measures = base.play(second[:-1])
        if terminated or measures["diverged"]:
            return f"the env flagged {measures.get('divergence_reason', 'a non-finite pelvis')}"
        obs, _, terminated, _, info = env.step(second[-1].astype(np.float32))
        if info["diverged"]:
            return f"the env flagged {info['divergence_reason']}"
        t, com = info["time"], np.asarray(info["com"])
        if terminated or not np.isfinite(obs).all() or not np.isfinite(com).all():
            return f"non-finite state at t = {t:.2f} s"
        if math.hypot(com[0], com[1]) > PLANAR_BOUND or com[2] > HEIGHT_BOUND:
            return f"centre of mass at {com.round(1).tolist()} m at t = {t:.2f} s"
        warnings = _mujoco_warnings(env)
        if warnings:
            return f"MuJoCo warnings {warnings} by t = {t:.2f} s"
    return None


def _engines() -> list:
    """PyBullet (slow: 60 to 75 s of CPU for the three patterns, half or more of it the held
    one's, its body curled up in many contacts) and MuJoCo (8 to 13 s; skipped without the
    mujoco package)."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        no_mujoco = pytest.mark.skip(reason="mujoco is not installed (it is in the test install: pip install '.[test]')")
        return [pytest.param("pybullet", marks=pytest.mark.slow), pytest.param("mujoco", marks=no_mujoco)]
    return [pytest.param("pybullet", marks=pytest.mark.slow), "mujoco"]


@pytest.mark.parametrize("pattern", PATTERNS)
@pytest.mark.parametrize("engine", _engines())
def test_no_action_pattern_diverges_in_20_seconds(engine: str, pattern: str) -> None:
    env = gym.make(ENV_ID, engine=engine, max_episode_steps=10**9)
    try:
        diverged = {seed: why for seed in SEEDS
                    if (why := divergence(env, stress_actions(pattern, seed), seed)) is not None}
    finally:
        env.close()
    assert diverged == {}, f"{len(diverged)} of {len(SEEDS)} {pattern} episodes diverged in {engine}: {diverged}"


def test_the_patterns_are_the_action_spaces_extremes() -> None:
    for pattern in PATTERNS:
        a = stress_actions(pattern, 3)
        assert a.shape == (EPISODE_SECONDS * CONTROL_HZ, NUM_MOTORS) and set(np.unique(a)) == {-1.0, 1.0}
    assert (stress_actions("held", 0) == 1.0).all()
    alternating = stress_actions("alternating", 0)
    assert (alternating[0::2] == 1.0).all() and (alternating[1::2] == -1.0).all()
    assert (np.diff(stress_actions("alternating", 7), axis=0) != 0).all()  # every motor flips every step
    bang = stress_actions("bang_bang", 1)
    assert 0.45 < (bang > 0).mean() < 0.55 and (bang[1:] != bang[:-1]).any(axis=0).all()
