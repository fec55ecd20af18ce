"""Courses of waypoints for ``HumanoidCrawlNavigate-v0``: drawn per seed, or given and checked.

A course is an ``(n, 2)`` array of planar waypoints (x, y in metres, world axes), to be reached
in order by a body that stands at the origin facing +x (the env's Starting State). Its legs are
the segments origin -> first waypoint -> second -> ...; a leg's *turn* is the change of
direction from the leg before it (the first leg's, from +x, the way the body faces).

The drawn courses are the ones issue 48 asks for: 3 waypoints, legs of 1.5 to 3 m, turns of up
to 90 degrees either way, each leg's length and turn drawn uniformly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

DEFAULT_COURSE_WAYPOINTS = 3
"""Waypoints of a drawn course (issue 48's courses: "3 waypoints")."""
DEFAULT_LEG_METRES = (1.5, 3.0)
"""m, the range a drawn leg's length is drawn from (issue 48: "1.5 to 3 m apart"). 1.5 m is
about the body's length lying down, so no waypoint is reached by falling towards it (the limp
body's centre of mass lands 0.55 m from where it stood); 3 m is about a third of what the
fastest gait evolved here covers in a 20 s trial (10 m, ga-integral)."""
DEFAULT_MAX_TURN_DEGREES = 90.0
"""degrees, the largest turn a drawn leg makes (issue 48: "turns up to 90 degrees"), either way."""
DEFAULT_REACH_RADIUS = 0.5
"""m: a waypoint is reached when the centre of mass comes within this planar distance of it.
Under a third of the body's 1.75 m, so that a body lying with its centre of mass inside has its
trunk over the waypoint; about the goal radius of legged navigation benchmarks scaled to the body."""
COURSE_SECONDS = 60.0
"""s, the time limit of a course (the registration's ``max_episode_steps`` at 60 Hz): three
legs of at most 3 m, 9 m, take the fastest gait measured here (10 m in 18 s, 0.6 m/s) 15 s and
a gait of a quarter of its speed the whole minute, after the 2 s start."""
MAX_GAIT_SPEED = 0.6
"""m/s, the speed of the fastest gait measured here (ga-integral, 10 m in 18 s): what a course's
length is judged against, for the time it has."""
MAX_COURSE_METRES = MAX_GAIT_SPEED * COURSE_SECONDS
"""m, the longest accepted course (the summed length of its legs), 36 m: :data:`MAX_GAIT_SPEED`
times :data:`COURSE_SECONDS`. A longer course could not be finished within the time limit by
any gait this body is known to have, so its waypoints are out of reach."""
MAX_WAYPOINTS = 100
"""The most waypoints a course may have (each costs a few floats a step; a longer list is a typo)."""


def _is_real(x: Any) -> bool:
    return not isinstance(x, (bool, np.bool_)) and isinstance(x, (int, float, np.integer, np.floating))


def draw_course(rng: np.random.Generator, waypoints: int = DEFAULT_COURSE_WAYPOINTS,
                leg_metres: Sequence[float] = DEFAULT_LEG_METRES,
                max_turn_degrees: float = DEFAULT_MAX_TURN_DEGREES) -> np.ndarray:
    """A course of ``waypoints`` waypoints (``(n, 2)``, m) drawn from ``rng``: for each leg in
    turn, its turn (uniform in +-``max_turn_degrees``) then its length (uniform in
    ``leg_metres``), the first leg turning from +x."""
    low, high = leg_metres
    limit = math.radians(max_turn_degrees)
    points, here, direction = [], np.zeros(2), 0.0
    for _ in range(waypoints):
        direction += float(rng.uniform(-limit, limit))
        here = here + float(rng.uniform(low, high)) * np.array((math.cos(direction), math.sin(direction)))
        points.append(here)
    return np.array(points, dtype=np.float64)


def course_length(course: np.ndarray) -> float:
    """m, the summed length of the course's legs, from the origin through every waypoint."""
    legs = np.diff(np.vstack((np.zeros(2), course)), axis=0)
    return float(np.hypot(legs[:, 0], legs[:, 1]).sum())


def check_course(waypoints: Any, what: str = "waypoints") -> np.ndarray:
    """``waypoints`` as an ``(n, 2)`` float array, or ValueError of one line naming the problem:
    a list of 1 .. :data:`MAX_WAYPOINTS` [x, y] pairs of finite numbers (m) whose legs sum to at
    most :data:`MAX_COURSE_METRES`."""
    accepted = (f"a list of 1 to {MAX_WAYPOINTS} [x, y] waypoints in metres, the body starting at the origin "
                f"facing +x")
    if isinstance(waypoints, np.ndarray):
        if waypoints.dtype.kind not in "fiu":
            raise ValueError(f"{what} must be {accepted}; got an array of {waypoints.dtype}")
    elif isinstance(waypoints, (list, tuple)):
        for i, point in enumerate(waypoints):
            if not (isinstance(point, (list, tuple, np.ndarray)) and all(_is_real(v) for v in point)):
                raise ValueError(f"{what} must be {accepted}; waypoint {i} is {point!r}")
    else:
        raise ValueError(f"{what} must be {accepted}; got {waypoints!r}")
    try:
        course = np.asarray(waypoints, dtype=np.float64)
    except (TypeError, ValueError):  # ragged
        raise ValueError(f"{what} must be {accepted}; got {waypoints!r}") from None
    if course.ndim != 2 or course.shape[1] != 2 or not 1 <= len(course) <= MAX_WAYPOINTS:
        raise ValueError(f"{what} must be {accepted}; got an array of shape {course.shape}")
    if not np.isfinite(course).all():
        raise ValueError(f"{what} must be finite numbers (m); waypoint {int(np.flatnonzero(~np.isfinite(course).all(1))[0])} "
                         f"is {course[~np.isfinite(course).all(1)][0].tolist()}")
    check_reach(course, COURSE_SECONDS, what)
    return course


def check_reach(course: np.ndarray, seconds: float, what: str = "waypoints", limit: str = "limit",
                knob: str | None = None) -> None:
    """ValueError of one line when ``course`` is longer than the fastest gait measured walks in
    ``seconds`` (:data:`MAX_GAIT_SPEED`): its waypoints are out of reach in that time (``limit``
    names it: the course's time limit, a trial; ``knob``, what sets that time, ends the line with
    the seconds the course needs)."""
    length, reach = course_length(course), MAX_GAIT_SPEED * seconds
    if length > reach + 1e-9:
        way_out = "" if knob is None else (f"; lengthen the {limit} ({knob}) to at least "
                                           f"{math.ceil(length / MAX_GAIT_SPEED):g} s, or shorten the course")
        raise ValueError(f"{what} are out of reach: the course is {length:.1f} m long, and at most {reach:g} m can "
                         f"be walked in the {seconds:g} s {limit} ({MAX_GAIT_SPEED:g} m/s, the fastest gait measured)"
                         + way_out)
