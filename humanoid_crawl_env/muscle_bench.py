"""What the muscles cost: the MuJoCo twin's ``env.step`` per simulated second, muscles against torques.

    python -m humanoid_crawl_env.muscle_bench [--seconds 20] [--repeats 5]

Times, in one run and on one core, ``env.step`` of the MuJoCo twin with the paper's torque motors
(``actuation="torque"``) and with the 46 muscles (``actuation="muscle"``: tendon wrapping,
activation dynamics and the metabolic tally after every physics step, :mod:`.muscles`), each
replaying a fixed pattern of actions from the same start; repeats are interleaved and the
fastest of each simulated second is kept, as :mod:`.bench` does. Prints the ratio (issue 49's
goal: at most 1.5). ``humanoid-crawl bench`` prints the same section at its end.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

from . import ENV_ID
from .bench import CHUNK_STEPS, chunked, check_settings
from .muscles import NUM_MUSCLES

MUSCLE_GOAL = 1.5
"""The goal of issue 49: the muscle body at most 1.5x the torque body's cost per simulated second."""


def _pattern(steps: int, control_hz: int, width: int, low: float) -> np.ndarray:
    """A fixed action pattern: sines of 1 Hz at shifted phases, in [-0.6, 0.6] or, for muscles
    (``low`` 0), in [0.2, 0.8]."""
    t = np.arange(steps)[:, None] / control_hz
    wave = np.sin(2 * np.pi * t + np.arange(width))
    return (0.6 * wave if low < 0 else 0.5 + 0.3 * wave).astype(np.float32)


def time_actuation(actuation: str, seconds: float) -> np.ndarray:
    """Per-chunk wall seconds of ``env.step`` of the MuJoCo twin with ``actuation``."""
    env = gym.make(ENV_ID, engine="mujoco", actuation=actuation, max_episode_steps=10**9)
    control_hz = env.unwrapped.control_hz
    width = NUM_MUSCLES if actuation == "muscle" else 20
    actions = list(_pattern(int(seconds * control_hz), control_hz, width, 0.0 if actuation == "muscle" else -1.0))
    env.reset(seed=0)
    step = env.step
    chunks = chunked(lambda i: step(actions[i]), len(actions))
    env.close()
    return chunks


def muscle_rates(seconds: float = 20.0, repeats: int = 5) -> dict[str, float]:
    """Wall seconds per simulated second of the torque and the muscle twin (``"torque"``, ``"muscle"``)."""
    check_settings(seconds, repeats)
    chunks = int(seconds * 60) // CHUNK_STEPS
    best = {name: np.full(chunks, np.inf) for name in ("torque", "muscle")}
    for _ in range(repeats):
        for name in best:
            best[name] = np.minimum(best[name], time_actuation(name, seconds))
    return {name: float(c.sum()) / seconds for name, c in best.items()}


def print_muscles(seconds: float = 20.0, repeats: int = 5) -> None:
    """The bench's muscle section: both costs and their ratio against :data:`MUSCLE_GOAL`."""
    rates = muscle_rates(seconds, repeats)
    print(f"\nthe muscle body (issue 49): MuJoCo env.step, {seconds:g} simulated s x {repeats} repeats, one core")
    print(f"{'actuation':32s} {'ms per sim s':>12s} {'x real time':>11s}")
    for name, cost in rates.items():
        print(f"{name:32s} {cost * 1e3:12.1f} {1 / cost:11.1f}")
    print("ratios")
    print(f"  muscle / torque, per sim s      {rates['muscle'] / rates['torque']:6.3f}   (goal <= {MUSCLE_GOAL:g})")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per timing")
    parser.add_argument("--repeats", type=int, default=5, help="interleaved repeats; the fastest is kept")
    args = parser.parse_args(argv)
    try:
        check_settings(args.seconds, args.repeats)
    except ValueError as e:
        parser.error(str(e))
    print_muscles(args.seconds, args.repeats)


if __name__ == "__main__":
    main()
