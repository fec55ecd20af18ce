"""Markers drawn on ``rgb_array`` frames only: waypoints of a course, say, seen in a GIF.

A marker is a ring on the ground (its radius in m, the waypoint's reach radius) and a pole at
its centre, in a colour. An env's :attr:`~.body_env.HumanoidCrawlBodyEnv.render_markers` holds
them; each engine draws them into its frame and nowhere else: PyBullet by projecting them
through the frame's own camera and painting the pixels over the image
(:func:`paint_markers`), MuJoCo by adding visual geoms to its renderer's scene after the
scene is built from the model. Neither touches the simulated world (no body, no geom of the
model), so a run's physics, and every score of it, is the same with markers and without.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

POLE_METRES = 0.6
"""m, the height of a marker's pole (about the height of the body lying on its side, so a
pole shows above it)."""
REACHED_RGB = (40, 180, 60)
TARGET_RGB = (240, 200, 0)
AHEAD_RGB = (220, 40, 40)
"""Colours of a course's markers: reached (green), the current target (yellow), still ahead (red)."""


@dataclass(frozen=True)
class Marker:
    """A ring of ``radius`` m on the ground at ``(x, y)`` (m, world axes) and a pole, in ``rgb``."""

    x: float
    y: float
    radius: float
    rgb: tuple[int, int, int]


def course_markers(course: np.ndarray, reached: int, radius: float) -> tuple[Marker, ...]:
    """One marker per waypoint of ``course`` (``(n, 2)`` m), coloured by whether it is reached
    (the first ``reached``), the target, or ahead; rings of the reach ``radius`` (m)."""
    return tuple(Marker(float(x), float(y), float(radius),
                        REACHED_RGB if i < reached else TARGET_RGB if i == reached else AHEAD_RGB)
                 for i, (x, y) in enumerate(np.asarray(course, dtype=np.float64)))


def _outline(marker: Marker, ground: float) -> np.ndarray:
    """World points (n, 3) of a marker: its ring at ``ground`` height and its pole."""
    angles = np.linspace(0.0, 2.0 * np.pi, 96, endpoint=False)
    ring = np.stack((marker.x + marker.radius * np.cos(angles), marker.y + marker.radius * np.sin(angles),
                     np.full_like(angles, ground)), axis=1)
    heights = np.linspace(ground, ground + POLE_METRES, 40)
    pole = np.stack((np.full_like(heights, marker.x), np.full_like(heights, marker.y), heights), axis=1)
    return np.vstack((ring, pole))


def paint_markers(image: np.ndarray, markers: Sequence[Marker], view: Sequence[float], projection: Sequence[float],
                  ground: float = 0.01, dot: int = 1) -> np.ndarray:
    """``image`` (h, w, 3 uint8) with ``markers`` painted over it, projected through OpenGL's
    column-major 4 x 4 ``view`` and ``projection`` matrices (PyBullet's ``computeViewMatrix``
    and ``computeProjectionMatrixFOV``, the frame's own): each outline point a square of
    ``2 dot + 1`` pixels; points behind the camera are left out. Drawn over the body (no depth
    test): a marker is always seen."""
    out = np.array(image, copy=True)
    h, w = out.shape[:2]
    transform = np.asarray(projection, dtype=np.float64).reshape(4, 4).T @ np.asarray(view, dtype=np.float64).reshape(4, 4).T
    for marker in markers:
        points = _outline(marker, ground)
        clip = np.hstack((points, np.ones((len(points), 1)))) @ transform.T
        ahead = clip[:, 3] > 1e-6
        ndc = clip[ahead, :2] / clip[ahead, 3:4]
        cols = np.round((ndc[:, 0] + 1.0) * 0.5 * w).astype(int)
        rows = np.round((1.0 - ndc[:, 1]) * 0.5 * h).astype(int)
        for dr in range(-dot, dot + 1):
            for dc in range(-dot, dot + 1):
                r, c = rows + dr, cols + dc
                inside = (r >= 0) & (r < h) & (c >= 0) & (c < w)
                out[r[inside], c[inside]] = marker.rgb
    return out


def add_scene_markers(scene: object, markers: Sequence[Marker], ground: float = 0.005) -> None:
    """Add ``markers`` to a built ``mujoco.MjvScene`` as visual geoms (a flat translucent disc
    of the ring's radius and a capsule pole each), as many as its ``maxgeom`` leaves room for:
    the scene is drawn, the model and its data are not touched."""
    import mujoco

    identity = np.eye(3).flatten()
    for marker in markers:
        rgba = np.array([*(v / 255.0 for v in marker.rgb), 0.6])
        for kind, size, z in ((mujoco.mjtGeom.mjGEOM_CYLINDER, [marker.radius, 0.004, 0.0], ground),
                              (mujoco.mjtGeom.mjGEOM_CAPSULE, [0.02, POLE_METRES / 2, 0.0], ground + POLE_METRES / 2)):
            if scene.ngeom >= scene.maxgeom:  # type: ignore[attr-defined]
                return
            geom = scene.geoms[scene.ngeom]  # type: ignore[attr-defined]
            mujoco.mjv_initGeom(geom, kind, np.array(size), np.array([marker.x, marker.y, z]), identity, rgba)
            scene.ngeom += 1  # type: ignore[attr-defined]
