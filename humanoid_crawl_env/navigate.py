"""``HumanoidCrawlNavigate-v0``: the humanoid of Rosen (2008) following a course of waypoints.

``gym.make("humanoid_crawl_env:HumanoidCrawlNavigate-v0", engine=...)`` comes to
:func:`~.engines.make_navigate_env`, which picks the engine. The task lives in :class:`NavigationTask`, engine-neutral like the body
env it is laid over: :class:`HumanoidCrawlNavigateEnv` is it on PyBullet
(:class:`~.env.HumanoidCrawlEnv`), :class:`~.navigate_mujoco.HumanoidCrawlNavigateMujocoEnv`
on MuJoCo. The body, its physics, action space, energy tally, divergence contract and every
keyword of ``HumanoidCrawl-v0`` are unchanged; what the task adds is in
:class:`NavigationTask`'s manual.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from .course import (DEFAULT_COURSE_WAYPOINTS, DEFAULT_LEG_METRES, DEFAULT_MAX_TURN_DEGREES, DEFAULT_REACH_RADIUS,
                     MAX_COURSE_METRES, MAX_WAYPOINTS, check_course, draw_course)
from .directed import pelvis_heading
from .env import HumanoidCrawlEnv

def _is_number(x: Any) -> bool:
    return not isinstance(x, (bool, np.bool_)) and isinstance(x, (int, float, np.integer, np.floating))


def _is_integer(x: Any) -> bool:
    return not isinstance(x, (bool, np.bool_)) and isinstance(x, (int, np.integer))


TARGET_OBS_SIZE = 2
"""Entries the task appends to the body's observation: the current target in the body's frame."""


class NavigationTask:
    """HumanoidCrawlNavigate-v0's manual, for both engines. Everything not said here is
    ``HumanoidCrawl-v0``'s (:class:`~.body_env.HumanoidCrawlBodyEnv`'s manual): the body, the
    Action Space, the physics, the energy tally, Starting State, the divergence contract and
    every keyword.

    ## Description
    The body stands at the origin facing +x and is to reach a course of waypoints in order
    (§1's abstraction layer: commands in, a route followed). A course is drawn per reset seed
    (:func:`~.course.draw_course`: 3 waypoints, legs of 1.5 to 3 m, turns of up to 90 degrees
    either way, the first from +x), or given (``waypoints``, or ``reset(options={"waypoints":
    ...})`` for one episode). A waypoint is reached when the whole-body centre of mass comes
    within ``reach_radius`` (planar) of it, from ``start_time`` (2 s, §2.4) on; then the next one
    is the target. ``env.unwrapped.course`` is this episode's course, ``(n, 2)`` m.

    ## Observation Space
    The body's observation (53 entries, 59 with ``contact_sensors``) followed by the current
    target in the body's frame now: its planar offset from the centre of mass along the pelvis's
    heading and to its left (m; :func:`~.directed.pelvis_heading`), ``(0, 0)`` once the course
    is done.

    ## Rewards
    ``reward = reward_progress + reward_energy``: ``reward_progress`` is the step's decrease of
    the planar distance from the centre of mass to the current target (m; zero before
    ``start_time``, and on the step a waypoint is reached it is measured to the waypoint just
    reached), ``reward_energy = -energy_weight x step_energy`` as in ``HumanoidCrawl-v0``.
    Summed over a course it is the distance closed towards the waypoints minus ``energy_weight x
    energy``; no bonus for reaching one.

    ## Info (every step, besides the body's)
    | key | meaning | unit |
    |---|---|---|
    | ``waypoints_reached`` | waypoints reached so far | - |
    | ``course_done`` | whether every waypoint is reached | - |
    | ``target`` | the current target (x, y), or None once the course is done | m |
    | ``target_distance`` | planar distance from the centre of mass to it (0 once done) | m |
    | ``path_length`` | planar path of the centre of mass since ``start_time``, summed over control steps | m |
    | ``course_progress`` | the course closed: the legs of the waypoints reached, and of the leg to the target its length less the distance left (never below 0); 0 before ``start_time``; the problem's fitness ``course_progress`` | m |
    | ``energy`` | the body's: sum of abs(torque) x physics_dt since reset (§3); under muscles the metabolic energy | N·m·s (J under muscles) |
    | ``waypoints`` | only from ``reset()``: the course | m |

    ## Episode End
    ``terminated`` when the last waypoint is reached (``course_done``), or when the physics
    diverges (the body's contract: ``diverged``, ``termination_reason``). ``truncated`` at the
    time limit, :data:`~.course.COURSE_SECONDS` (60 s, 3600 steps at 60 Hz), by the
    ``TimeLimit`` that registration adds.

    ## Arguments
    The body's keywords, and (each checked when the env is made: one line naming the problem):

    | keyword | default | accepted | meaning |
    |---|---|---|---|
    | ``waypoints`` | None | None, or 1 to 100 [x, y] pairs (m), legs summing to at most 36 m | a fixed course for every episode; None draws one per seed |
    | ``course_waypoints`` | 3 | integer, 1 .. 100 | waypoints of a drawn course |
    | ``leg_metres`` | (1.5, 3.0) | [low, high], 0 < low <= high, course_waypoints x high <= 36 m | the range a drawn leg's length is drawn from |
    | ``max_turn_degrees`` | 90.0 | 0 .. 180 | the largest turn of a drawn leg, either way |
    | ``reach_radius`` | 0.5 | 0 < m <= 5 | how near the centre of mass must come to a waypoint (:data:`~.course.DEFAULT_REACH_RADIUS`) |

    A course longer than :data:`~.course.MAX_COURSE_METRES` (36 m: 0.6 m/s, the fastest gait
    measured, for the 60 s limit) is out of reach and refused.

    ## Determinism
    The body's draws come first from ``reset(seed=...)``'s generator, in the body's order, then
    the course: the world of a seed is ``HumanoidCrawl-v0``'s, and the same seed and actions
    give bit-identical observations, rewards and info.

    ## Version History
    * v0: initial release.
    """

    course: np.ndarray
    """This episode's waypoints, ``(n, 2)``, m."""

    def __init__(self, waypoints: Sequence[Sequence[float]] | None = None,
                 course_waypoints: int = DEFAULT_COURSE_WAYPOINTS,
                 leg_metres: Sequence[float] = DEFAULT_LEG_METRES,
                 max_turn_degrees: float = DEFAULT_MAX_TURN_DEGREES,
                 reach_radius: float = DEFAULT_REACH_RADIUS, **body_kwargs: Any) -> None:
        self._fixed_course = None if waypoints is None else check_course(waypoints)
        if not (_is_integer(course_waypoints) and 1 <= course_waypoints <= MAX_WAYPOINTS):
            raise ValueError(f"course_waypoints must be an integer in 1..{MAX_WAYPOINTS}; got {course_waypoints!r}")
        if not (isinstance(leg_metres, (list, tuple, np.ndarray)) and len(leg_metres) == 2
                and all(_is_number(x) and math.isfinite(x) for x in leg_metres)
                and 0 < leg_metres[0] <= leg_metres[1]):
            raise ValueError(f"leg_metres must be [low, high] with 0 < low <= high (m); got {leg_metres!r}")
        if course_waypoints * leg_metres[1] > MAX_COURSE_METRES:
            raise ValueError(f"course_waypoints x leg_metres[1] must be at most {MAX_COURSE_METRES:g} m (a drawn "
                             f"course out of reach); got {course_waypoints} x {leg_metres[1]:g} m")
        if not (_is_number(max_turn_degrees) and 0 <= max_turn_degrees <= 180):
            raise ValueError(f"max_turn_degrees must be a number in [0, 180]; got {max_turn_degrees!r}")
        if not (_is_number(reach_radius) and 0 < reach_radius <= 5):
            raise ValueError(f"reach_radius must be a number in (0, 5] (m); got {reach_radius!r}")
        self.course_waypoints, self.max_turn_degrees = int(course_waypoints), float(max_turn_degrees)
        self.leg_metres = (float(leg_metres[0]), float(leg_metres[1]))
        self.reach_radius = float(reach_radius)
        super().__init__(**body_kwargs)
        EzPickle.__init__(self, waypoints=waypoints, course_waypoints=course_waypoints, leg_metres=leg_metres,
                          max_turn_degrees=max_turn_degrees, reach_radius=reach_radius, **body_kwargs)
        size = self.observation_space.shape[0] + TARGET_OBS_SIZE
        self.observation_space = spaces.Box(-np.inf, np.inf, (size,), np.float32)
        self.course = self._fixed_course if self._fixed_course is not None else np.zeros((0, 2))
        self._start_task()

    def _start_task(self) -> None:
        """The task's state at reset: no waypoint reached, no path walked."""
        self._reached, self._path_length, self._last_xy = 0, 0.0, None
        self._target_distance = self._distance_to_target()
        points = np.vstack((np.zeros(2), self.course))
        self._legs = np.hypot(*np.diff(points, axis=0).T) if len(self.course) else np.zeros(0)
        """m, each leg's length: origin -> first waypoint -> ..."""

    def _course_progress(self) -> float:
        """m of the course closed (Info's ``course_progress``), 0 before ``start_time``."""
        if self._last_xy is None:  # no sane step from start_time on yet
            return 0.0
        done = float(self._legs[:self._reached].sum())
        if self._reached < len(self.course):
            done += max(0.0, float(self._legs[self._reached]) - self._target_distance)
        return done

    def _distance_to_target(self) -> float:
        if self._reached >= len(self.course):
            return 0.0
        target = self.course[self._reached]
        return math.hypot(target[0] - self._com[0], target[1] - self._com[1])

    # -- Gymnasium API ---------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        course = None
        if options is not None:
            unknown = sorted(set(options) - {"waypoints"})
            if unknown:
                raise ValueError(f"reset options may only hold 'waypoints'; got {unknown}")
            if "waypoints" in options:
                course = check_course(options["waypoints"], "options['waypoints']")
        obs, info = super().reset(seed=seed, options=options)
        if course is None:
            course = self._fixed_course if self._fixed_course is not None else \
                draw_course(self.np_random, self.course_waypoints, self.leg_metres, self.max_turn_degrees)
        self.course = course
        self._start_task()
        return self._task_observation(obs), {**self._task_info(info, 0.0), "waypoints": self.course.copy()}

    def step(self, action):
        obs, _, terminated, truncated, info = super().step(action)
        progress = 0.0 if terminated else self._advance(info["time"])
        info = self._task_info(info, progress)
        return (self._task_observation(obs), progress + info["reward_energy"], terminated or info["course_done"],
                truncated, info)

    def _advance(self, now: float) -> float:
        """The path and the waypoints after a sane control step ending at ``now`` (s); returns the
        step's progress towards the target (m)."""
        x, y = float(self._com[0]), float(self._com[1])
        if now < self.start_time or self._reached >= len(self.course):
            self._target_distance = self._distance_to_target()
            return 0.0
        if self._last_xy is not None:
            self._path_length += math.hypot(x - self._last_xy[0], y - self._last_xy[1])
        self._last_xy = (x, y)
        distance = self._distance_to_target()
        progress = self._target_distance - distance
        while distance <= self.reach_radius and self._reached < len(self.course):
            self._reached += 1
            distance = self._distance_to_target()
        self._target_distance = distance
        return progress

    def _task_observation(self, body_obs: np.ndarray) -> np.ndarray:
        """The body's observation and the target in the body's frame (m), as float32."""
        forward = left = 0.0
        if self._reached < len(self.course):
            dx, dy = self.course[self._reached][0] - self._com[0], self.course[self._reached][1] - self._com[1]
            heading = pelvis_heading(body_obs[40:44].tolist())
            c, s = math.cos(heading), math.sin(heading)
            forward, left = c * dx + s * dy, -s * dx + c * dy
        return np.concatenate((body_obs, np.array((forward, left), dtype=np.float32)))

    def _task_info(self, info: dict[str, Any], progress: float) -> dict[str, Any]:
        done = self._reached >= len(self.course)
        info.update(reward_progress=progress, waypoints_reached=self._reached, course_done=done,
                    target=None if done else self.course[self._reached].copy(),
                    target_distance=self._target_distance, path_length=self._path_length,
                    course_progress=self._course_progress())
        return info

    def play(self, actions: np.ndarray) -> tuple[bool, dict[str, Any]]:
        """Step an open-loop action sequence, shape (n, 20) (n, 40 under muscles), through :meth:`step` (the course needs
        the centre of mass every step, so there is no shortcut), until the course is done or the
        physics diverges. Returns ``(diverged, info)``: ``True`` only for a divergence (a finished
        course is ``info["course_done"]``), as the body env's ``play`` says."""
        a = np.asarray(actions)
        if a.ndim != 2:
            raise ValueError(f"actions must have shape (n, {self.action_space.shape[0]}); got {a.shape}")
        return self.play_policy(lambda _obs, t: a[int(round(t * self.control_hz))], len(a), None)

    def play_policy(self, act: Callable[[np.ndarray, float], np.ndarray], steps: int,
                    observation: np.ndarray | None) -> tuple[bool, dict[str, Any]]:
        """Step ``act(observation, time)`` for up to ``steps`` control steps through :meth:`step`,
        from the current state and its ``observation``, until the course is done or the physics
        diverges. Returns ``(diverged, info)`` as :meth:`play`."""
        self._check_open("play_policy")
        obs, info = observation, self._task_info(self._measures(), 0.0)
        for i in range(steps):
            obs, _, terminated, _, info = self.step(act(obs, i / self.control_hz))
            if terminated:
                break
        return bool(info["diverged"]), info


class HumanoidCrawlNavigateEnv(NavigationTask, HumanoidCrawlEnv):
    """``HumanoidCrawlNavigate-v0`` on PyBullet: :class:`NavigationTask` over
    :class:`~.env.HumanoidCrawlEnv` (its Rendering, Closing and Determinism hold)."""
