"""Replaying a saved controller: in the PyBullet GUI, or into a GIF or MP4."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from humanoid_crawl_env.body_record import body_mismatch

from ..contract.controllers import OpenLoopController
from ..graphs.controller_files import body_of, load_controller
from ..graphs.sensory_graph import SensoryGraphController


DIRECTED_MEASURES = ("yaw_change", "body_forward", "body_left")
"""The signed measures behind the directed objectives (rad, m, m; the env's ``info``,
:mod:`humanoid_crawl_env.directed`): how far a gait turned and went in the body's frame at the
start time, which its never-negative fitness does not tell."""


def replay(path: str | Path, gif: Path | None = None, mp4: Path | None = None, fps: int = 15,
           strip: Path | None = None, strip_frames: int = 6, allow_env_ids: tuple[str, ...] = (),
           seed: int = 0, env_kwargs: Mapping[str, Any] | None = None, follow: bool = False,
           nominal: bool = False) -> dict[str, Any]:
    """Run one trial of the controller in ``path`` on the problem it was made for; return its
    measures (and, for a sensory graph, ``sensors``: a line per sensor node, what it reads and
    where its edges go, which the command prints).

    ``seed`` is the trial's reset seed: on a varied world (``--problem robust``) it draws the
    start, the ground, the friction and the pushes. ``env_kwargs`` are laid over the file's
    own, to watch a gait on another world, e.g. ``{"terrain": "rough"}`` for one evolved on
    the flat (a closed-loop controller only on a world with the same observation). ``nominal``
    first takes the problem's nominal world, the robustness suite's ``nominal`` condition
    (:func:`~optimizers.common.trials.robustness.nominal_problem`: no start noise, rough ground,
    friction range or pushes; a cross-engine problem's first engine, PyBullet), so that a gait
    trained on varied worlds is seen on the paper's exact trial; ``env_kwargs`` then go over it
    (``{"engine": "mujoco"}``: the same in the twin).

    With ``gif`` or ``mp4``, frames from the following camera are written there; with
    ``strip``, a PNG of ``strip_frames`` frames side by side, from the start to the end of
    the trial at equal steps (a gait at a glance, small enough for a README); a strip may go
    with a GIF or an MP4, both from the one trial. Without any, the PyBullet GUI shows the
    trial in real time (needs a display). A trial whose physics diverged ends there; its
    measures then hold ``diverged``, the env's reason (and no number of it is a result).

    The measures: ``time`` (s), ``distance`` (m), ``energy`` (``energy_unit``), ``efficiency``;
    ``fitness``, the name of the problem's fitness, and its value under that name (a directed
    objective's, ``turn_left`` and so on, or ``safe_efficiency``); and the signed
    :data:`DIRECTED_MEASURES`."""
    controller, problem = load_controller(path, allow_env_ids, follow)  # follow: a path the user named
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0; got {seed!r}")
    if nominal:
        from ..trials.robustness import nominal_problem

        problem = nominal_problem(problem)
    if env_kwargs:
        problem = on_another_world(controller, problem, env_kwargs)
    if gif is not None and mp4 is not None:
        raise ValueError("choose one of gif and mp4 (a strip may go with either)")
    if strip is not None:
        if not 2 <= strip_frames <= problem.episode_steps + 1:
            raise ValueError(f"strip_frames must be in 2..{problem.episode_steps + 1}; got {strip_frames}")
        if Path(strip).suffix.lower() != ".png":
            raise ValueError(f"a strip is a PNG: its file must end in .png; got {strip}")
    video = gif or mp4
    rendering = video is not None or strip is not None
    if rendering and not 0 < fps <= problem.control_hz:
        raise ValueError(f"fps must be in 1..{problem.control_hz}; got {fps}")
    steps = problem.episode_steps
    every = max(1, problem.control_hz // fps)
    # render only the frames shown (rendering costs more than the physics), each once
    video_shots = set(range(0, steps + 1, every)) if video is not None else set()
    strip_shots = set(np.linspace(0, steps, strip_frames).round().astype(int).tolist()) if strip is not None else set()
    env = problem.make_env(render_mode="rgb_array" if rendering else "human")
    base = env.unwrapped
    obs, info = base.reset(seed=seed)
    frames = {0: base.render()} if rendering else {}
    times = np.arange(steps) / problem.control_hz
    planned = controller.actions(times) if isinstance(controller, OpenLoopController) else None
    last = 0
    for i, t in enumerate(times):
        action = planned[i] if planned is not None else controller.act(obs, float(t))
        obs, _, terminated, _, info = base.step(action)
        last = i + 1
        if last in video_shots or last in strip_shots or (terminated and strip is not None):  # a strip that blows up ends on it
            frames[last] = base.render()
        if terminated:
            break
    env.close()
    if strip is not None:
        shown = sorted(k for k in strip_shots if k <= last) + ([last] if last not in strip_shots else [])
        write_png(Path(strip), np.concatenate([frames[k] for k in shown], axis=1))
    if video is not None:
        write_video(Path(video), [frames[k] for k in sorted(video_shots) if k in frames], problem.control_hz / every)
    measures: dict[str, Any] = {k: float(info[k]) for k in ("time", "distance", "energy", "efficiency")}
    measures["fitness"] = problem.fitness  # the fitness it was made for, and its value on this trial
    if problem.fitness in info:  # every fitness of this package's envs; an allowed env of another may lack it
        measures[problem.fitness] = float(info[problem.fitness])
    measures |= {k: float(info[k]) for k in DIRECTED_MEASURES if k in info}
    measures["energy_unit"] = problem.energy_unit  # metabolic, or §3's
    if terminated:  # the physics diverged: what it measured is no result (the env's info says why)
        measures["diverged"] = str(info.get("divergence_reason") or info.get("termination_reason") or "diverged")
    if isinstance(controller, SensoryGraphController):
        measures["sensors"] = controller.sensors.describe(controller.frequencies_hz, controller.graph.layout)
    return measures


def on_another_world(controller: Any, problem: Any, env_kwargs: Mapping[str, Any]) -> Any:
    """``problem`` with ``env_kwargs`` laid over its own, checked: the keywords build an env, and
    a closed-loop controller gets the observation it was made for."""
    other = problem.with_env_kwargs(**env_kwargs)
    other.check()
    was, now = body_of(problem), body_of(other)
    differs = None if was is None or now is None else body_mismatch(was, now)
    if differs is not None:
        raise ValueError(f"env keywords {dict(env_kwargs)} change the body this controller was made for: {differs}")
    if not isinstance(controller, OpenLoopController):
        shapes = []
        for p in (problem, other):
            env = p.make_env()
            shapes.append(env.observation_space.shape)
            env.close()
        if shapes[0] != shapes[1]:
            raise ValueError(f"env keywords {dict(env_kwargs)} change the observation from {shapes[0]} to "
                             f"{shapes[1]}: this closed-loop controller reads {shapes[0]}")
    return other


def write_video(path: Path, frames: list[np.ndarray], fps: float) -> None:
    """Write frames as a GIF or (by the suffix) an MP4, through a temporary file that is read back
    (every frame there, else ``OSError``: a full disk must not leave a cut video) and renamed."""
    import imageio.v2 as imageio
    import imageio.v3 as iio

    from ..storage.results import write_bytes

    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise ValueError(f"video file must end in .gif or .mp4; got {path}")
    if suffix == ".gif":  # encoded in memory, then written atomically like every file of the tool
        data = iio.imwrite("<bytes>", frames, extension=".gif", duration=1000.0 / fps, loop=0)
        try:
            write_bytes(path, data)
        except OSError as e:
            raise OSError(f"writing {path} failed: {e.strerror or e}") from None
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=suffix)
    os.close(fd)
    try:
        # imageio-ffmpeg's bundled ffmpeg; 320x240 frames are multiples of the 8-pixel macro block
        imageio.mimsave(tmp, frames, fps=fps, macro_block_size=8, ffmpeg_log_level="quiet")
        with imageio.get_reader(tmp) as reader:
            written = reader.count_frames()
        if written != len(frames):
            raise OSError(f"{path}: the video was cut short, {written} of {len(frames)} frames (is the disk full?)")
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException as e:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(e, OSError) and not str(e).startswith(str(path)):
            why = "is the disk full?" if e.errno in (28, 32) else " ".join(str(e).split())[:200]
            raise OSError(f"writing {path} failed: ffmpeg could not write it ({why})") from None
        raise


def write_png(path: Path, image: np.ndarray) -> None:
    """Write an RGB(A) image as a PNG, atomically."""
    import imageio.v3 as iio

    from ..storage.results import write_bytes

    write_bytes(path, iio.imwrite("<bytes>", image, extension=".png"))
