"""One 20 s episode of HumanoidCrawl-v0 with a hand-made periodic torque pattern.

    python examples/periodic_crawl.py [--out results/periodic_crawl] [--seconds 20] [--fps 15]

Writes ``gait.gif`` and ``measures.json`` (the paper's distance, energy and efficiency)
into ``--out`` and prints the measures. The pattern is an antisymmetric 1 Hz crawl:
left and right hips, shoulders, knees and elbows swing in opposite phase (§2.4: "a human
walk or crawl is antisymmetric"). Nothing is learned here; it shows the environment.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path

import gymnasium as gym
import imageio.v2 as imageio
import numpy as np

import humanoid_crawl_env
from humanoid_crawl_env import MOTOR_NAMES


def crawl_pattern(t: float, amplitude: float = 0.6) -> np.ndarray:
    """Action at time ``t`` (s): left/right pairs in antiphase at 1 Hz, knees and elbows a quarter cycle later."""
    a = np.zeros(len(MOTOR_NAMES), dtype=np.float32)
    swing, lift = amplitude * np.sin(2 * np.pi * t), amplitude * np.cos(2 * np.pi * t)
    for name, value in {
        "left_hip_flexion": swing, "right_hip_flexion": -swing,
        "left_shoulder_flexion": -swing, "right_shoulder_flexion": swing,
        "left_knee_flexion": lift, "right_knee_flexion": -lift,
        "left_elbow_flexion": lift, "right_elbow_flexion": -lift,
        "waist_flexion": 0.5 * lift,
    }.items():
        a[MOTOR_NAMES.index(name)] = value
    return a


def write_atomically(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    with os.fdopen(fd, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


def main(argv: list[str] | None = None) -> dict[str, float]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/periodic_crawl"))
    parser.add_argument("--seconds", type=float, default=humanoid_crawl_env.EPISODE_SECONDS)
    parser.add_argument("--fps", type=int, default=15, help="GIF frames per second (<= 60)")
    args = parser.parse_args(argv)
    if not 0 < args.fps <= 60:
        parser.error(f"--fps must be in 1..60; got {args.fps}")
    args.out.mkdir(parents=True, exist_ok=True)

    env = gym.make("humanoid_crawl_env:HumanoidCrawl-v0", render_mode="rgb_array",
                   max_episode_steps=int(args.seconds * 60))
    control_hz = env.unwrapped.control_hz
    every = max(1, control_hz // args.fps)
    obs, info = env.reset(seed=0)
    frames, step, done = [env.render()], 0, False
    while not done:
        obs, reward, terminated, truncated, info = env.step(crawl_pattern(step / control_hz))
        step += 1
        done = terminated or truncated
        if step % every == 0:
            frames.append(env.render())
    env.close()

    gif = args.out / "gait.gif"
    fd, tmp = tempfile.mkstemp(dir=args.out, prefix=".gait.", suffix=".gif")
    os.close(fd)
    imageio.mimsave(tmp, frames, duration=1000 * every / control_hz, loop=0)
    os.replace(tmp, gif)
    measures = {k: float(info[k]) for k in ("time", "distance", "energy", "efficiency")}
    write_atomically(args.out / "measures.json", (json.dumps(measures, indent=2) + "\n").encode())
    print(f"{measures['time']:.1f} s crawl: distance {measures['distance']:.3f} m, "
          f"energy {measures['energy']:.0f} N·m·s, efficiency {measures['efficiency']:.3g} m/(N·m·s)")
    print(f"wrote {gif} ({len(frames)} frames) and {args.out / 'measures.json'}")
    return measures


if __name__ == "__main__":
    main()
