"""A controller following a course of ``HumanoidCrawlNavigate-v0``, scored as issue 48 scores one.

:func:`follow_course` steps the navigation env with a :class:`~.steering.SteeringController`
following the env's target, until the course is done, the physics diverges, or the env's time
limit (60 s); :func:`play_course` does the same for any controller that reads the navigation
observation (a PPO policy trained on the env, say). The course is the one the env draws for
the reset seed, or explicit waypoints given for the episode (``reset(options={"waypoints": ...})``,
the seed still drawing the rest of the world). The scores: waypoints reached (of the
course's), the time the course took (s, only when done), energy per metre of the centre of
mass's path (N·m·s per m) and the path's length over the course's straight-line length (origin
through every waypoint: 1.0 is a straight walk).

With ``frames``, the run is also rendered (``render_mode="rgb_array"``) every ``frame_every``
control steps, each waypoint drawn as a marker (:mod:`humanoid_crawl_env.render_markers`): in
the picture only, so the scores are those of the run without frames (tested).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from humanoid_crawl_env import NAVIGATE_ENV_ID
from humanoid_crawl_env.course import check_course, course_length

from .library_file import GaitLibrary, check_torque_body
from .steering import DEFAULT_HORIZON_CYCLES, SteeringController


@dataclass(frozen=True)
class CourseResult:
    """One course followed."""

    seed: int
    waypoints: int
    reached: int
    time: float | None
    """s to reach the last waypoint, or None when the course was not done."""
    energy_per_metre: float
    """N·m·s per m of the centre of mass's planar path (inf for no path)."""
    path_ratio: float
    """Path length over the course's straight-line length."""
    diverged: bool
    gaits: list[tuple[float, str | None]] = field(default_factory=list)
    """(time s, gait) at every switch (a library's steering; empty for another controller)."""

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


COURSE_CAMERA_METRES = 6.0
"""m from the following camera to the body in a course's frames: twice the replay's 3 m, so
that the next waypoint (up to 3 m away) is in the picture with the body."""

Act = Callable[[np.ndarray, float], np.ndarray]
"""A controller's step: the action (s) for the observation at ``time`` s."""


def play_course(env_kwargs: Mapping[str, Any], act: Act, seed: int, waypoints: Any = None,
                seconds: float | None = None, frames: list[np.ndarray] | None = None,
                frame_every: int = 4, camera_metres: float = COURSE_CAMERA_METRES) -> tuple[CourseResult, dict[str, Any]]:
    """``act`` stepped on ``HumanoidCrawlNavigate-v0`` of ``env_kwargs`` from reset seed ``seed``
    (the course it draws, or ``waypoints``, ``(n, 2)`` m) until the course is done, the physics
    diverges or the time limit (``seconds``; default the env's, 60 s). Returns the course's
    scores and the last step's ``info``; ``frames``, when given, gets the rendered frames
    (module docstring), one every ``frame_every`` control steps and the last, from the
    following camera ``camera_metres`` away."""
    kwargs = dict(env_kwargs)
    if seconds is not None:
        kwargs["max_episode_steps"] = int(round(seconds * kwargs.get("control_hz", 60)))
    if frames is not None:
        kwargs["render_mode"] = "rgb_array"
    options = None if waypoints is None else {"waypoints": check_course(waypoints)}
    env = gym.make(NAVIGATE_ENV_ID, **kwargs)
    try:
        obs, info = env.reset(seed=seed, options=options)
        course = info["waypoints"]
        base, step = env.unwrapped, 0
        hz = base.control_hz
        if frames is not None:
            base.render_distance = float(camera_metres)
            frames.append(_frame(base))
        while True:
            obs, _, terminated, truncated, info = env.step(np.asarray(act(obs, step / hz), dtype=np.float32))
            step += 1
            if frames is not None and (step % frame_every == 0 or terminated or truncated):
                frames.append(_frame(base))
            if terminated or truncated:
                break
    finally:
        env.close()
    path = info["path_length"]
    result = CourseResult(int(seed), len(course), int(info["waypoints_reached"]),
                          float(info["time"]) if info["course_done"] else None,
                          info["energy"] / path if path > 0 else math.inf, path / course_length(course),
                          bool(info["diverged"]))
    return result, info


def _frame(base: Any) -> np.ndarray:
    """A frame with the course drawn: reached waypoints green, the target yellow, the rest red."""
    from humanoid_crawl_env.render_markers import course_markers

    base.render_markers = course_markers(base.course, int(base._reached), base.reach_radius)
    return base.render()


def follow_course(library: GaitLibrary, seed: int, blend: bool = False,
                  env_kwargs: dict[str, Any] | None = None, seconds: float | None = None,
                  waypoints: Any = None, frames: list[np.ndarray] | None = None,
                  frame_every: int = 4, camera_metres: float = COURSE_CAMERA_METRES,
                  rule: str = "bearing", horizon_cycles: int = DEFAULT_HORIZON_CYCLES) -> CourseResult:
    """``library`` steered along the course ``HumanoidCrawlNavigate-v0`` draws for ``seed`` (or
    along ``waypoints``, ``(n, 2)`` m, the seed drawing the rest of the world), in the world of
    the library's ``env_kwargs`` (its engine among them) updated by ``env_kwargs``, for at most
    ``seconds`` (default: the env's time limit, 60 s); ``frames`` as :func:`play_course`'s; ``rule``
    and ``horizon_cycles`` the steering controller's (:data:`~.steering.RULES`).
    ``env_kwargs`` that change the body (:data:`~humanoid_crawl_env.body_record.BODY_KEYS`:
    strengths, springs, actuation) are refused in one line naming what differs
    (:meth:`~.library_file.GaitLibrary.check_body`)."""
    kwargs = {**library.env_kwargs, **(env_kwargs or {})}
    check_torque_body(kwargs)
    library.check_body(env_kwargs or {})  # its gaits on the body they were evolved on, or refused by name
    steer = SteeringController.from_library(library, blend=blend, control_hz=int(kwargs.get("control_hz", 60)),
                                            rule=rule, horizon_cycles=horizon_cycles)
    result, _ = play_course(kwargs, steer.act, seed, waypoints, seconds, frames, frame_every, camera_metres)
    return CourseResult(**{**result.to_dict(), "gaits": list(steer.switches)})
