"""The ground the humanoid stands on: the paper's flat plane (§2.1), rough ground, or a slope.

The paper trained on one flat plane and named "more varied environments" as the way to
robust movements (§4). Rough ground is a heightfield drawn anew for each reset seed; a slope
is the plane tilted about the y axis. Both keep the centre of mass's distance meaningful:
on rough ground it is measured in the horizontal (x, y) plane, as on flat ground; on a slope
in the slope's own plane (``Ground.axes``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as p
import pybullet_data

TERRAINS = ("flat", "rough", "slope")

DEFAULT_ROUGH_AMPLITUDE = 0.03
"""m, the rough ground's largest height above its lowest point, halved: heights span 0 to
2 x 0.03 = 6 cm. A foot is 7 cm high at the ankle and a stride covers a metre, so 3 cm bumps
unsettle a gait without making the ground a climb (a kerb is 10-15 cm)."""

DEFAULT_ROUGH_WAVELENGTH = 1.0
"""m, the typical distance between bumps: about a body's stride, so that no gait can step
over them all and none is tuned to one bump."""

DEFAULT_SLOPE_DEGREES = 5.0
"""Degrees of the slope, positive uphill along +x (the body faces +x). 5 degrees is a
wheelchair ramp's limit (1:12), steep enough to change a gait's cost, shallow enough to stand on."""

ROUGH_HALF_SIZE = 8.0
"""m, half the side of the rough patch around the start, which has flat ground beyond it.
The farthest evolved 20 s gaits moved 7-8 m; a larger patch costs more to build at every reset
(about 10 ms for this one, against about 0.6 s for a 20 s trial)."""

ROUGH_WAVES = 8
"""Plane waves summed into the rough ground: enough that it has no single direction."""

ROUGH_SAMPLES_PER_WAVELENGTH = 3
"""Heightfield points per wavelength (0.33 m apart by default): enough to keep each bump a bump.
Bullet collides a capsule with a heightfield triangle by triangle, so finer grids cost more:
on the bench's GA trials, 4 points made a simulated second on rough ground cost 1.8x one on
the plane, 2 points 1.4x, 1.5 points 1.3x (but then a bump is one facet)."""

_TAPER = 1.0
"""m at the patch's edge over which its heights fall to the flat ground's."""


@dataclass(frozen=True)
class Ground:
    """The ground of one episode in a PyBullet client."""

    bodies: tuple[int, ...]
    """PyBullet body ids (their friction is set by the caller)."""
    kind: str
    slope_degrees: float = 0.0
    heights: np.ndarray | None = None
    """For rough ground: heights (m) on the grid ``xs`` x ``xs``, row = y, column = x."""
    xs: np.ndarray | None = None

    @property
    def axes(self) -> np.ndarray | None:
        """(2, 3) unit vectors spanning the slope's plane (uphill, and y), or None for ground
        whose distance is the horizontal (x, y) one."""
        if self.kind != "slope":
            return None
        a = math.radians(self.slope_degrees)
        return np.array([[math.cos(a), 0.0, math.sin(a)], [0.0, 1.0, 0.0]])

    def max_height(self, x0: float, y0: float, x1: float, y1: float) -> float:
        """The highest the ground gets (m) over the box [x0, x1] x [y0, y1]: exact on flat ground
        and slopes; on rough ground the highest grid point of the cells the box touches, an
        upper bound (Bullet's triangles lie below their corners)."""
        if self.kind == "slope":
            return max(self.height(x0, y0), self.height(x1, y0))
        if self.kind == "flat" or self.heights is None or self.xs is None:
            return 0.0
        xs, step = self.xs, self.xs[1] - self.xs[0]
        i0, i1 = (int(np.floor((v - xs[0]) / step)) for v in (x0, x1))
        j0, j1 = (int(np.floor((v - xs[0]) / step)) for v in (y0, y1))
        n = len(xs)
        i0, j0 = max(i0, 0), max(j0, 0)
        i1, j1 = min(i1 + 1, n - 1), min(j1 + 1, n - 1)
        if i0 > i1 or j0 > j1:  # beyond the patch: the flat ground
            return 0.0
        return float(self.heights[j0:j1 + 1, i0:i1 + 1].max())

    def height(self, x: float, y: float) -> float:
        """The ground's height (m) at (x, y), bilinear between grid points on rough ground."""
        if self.kind == "slope":
            return x * math.tan(math.radians(self.slope_degrees))
        if self.kind == "flat" or self.heights is None or self.xs is None:
            return 0.0
        xs, h = self.xs, self.heights
        step = xs[1] - xs[0]
        fx, fy = (x - xs[0]) / step, (y - xs[0]) / step
        if not (0 <= fx < len(xs) - 1 and 0 <= fy < len(xs) - 1):
            return 0.0
        i, j = int(fx), int(fy)
        tx, ty = fx - i, fy - j
        top = h[j, i] * (1 - tx) + h[j, i + 1] * tx
        bottom = h[j + 1, i] * (1 - tx) + h[j + 1, i + 1] * tx
        return float(top * (1 - ty) + bottom * ty)


def rough_heights(rng: np.random.Generator, amplitude: float, wavelength: float) -> tuple[np.ndarray, np.ndarray]:
    """Heights (m, from 0 to 2 x ``amplitude``) of a rough patch and its grid coordinates.

    A sum of ``ROUGH_WAVES`` plane waves of random direction, phase and wavelength (0.7 to 1.3
    x ``wavelength``), scaled to span 2 x ``amplitude``, sampled ``ROUGH_SAMPLES_PER_WAVELENGTH``
    times a wavelength (Bullet's triangles join the samples), and
    tapered to 0 over the last metre of the patch so that it meets the flat ground beyond."""
    directions = rng.uniform(0.0, 2.0 * math.pi, ROUGH_WAVES)
    lengths = wavelength * rng.uniform(0.7, 1.3, ROUGH_WAVES)
    phases = rng.uniform(0.0, 2.0 * math.pi, ROUGH_WAVES)
    step = wavelength / ROUGH_SAMPLES_PER_WAVELENGTH
    n = 2 * int(math.ceil(ROUGH_HALF_SIZE / step)) + 1
    xs = (np.arange(n) - (n - 1) / 2) * step
    x, y = np.meshgrid(xs, xs, indexing="xy")
    h = np.zeros_like(x)
    for d, length, phase in zip(directions, lengths, phases):
        h += np.sin(2.0 * math.pi / length * (math.cos(d) * x + math.sin(d) * y) + phase)
    h = (h - h.min()) / (h.max() - h.min()) * 2.0 * amplitude
    edge = ROUGH_HALF_SIZE - np.maximum(np.abs(x), np.abs(y))
    return h * np.clip(edge / _TAPER, 0.0, 1.0), xs


def build_ground(client: int, kind: str, *, rng: np.random.Generator | None = None,
                 amplitude: float = DEFAULT_ROUGH_AMPLITUDE, wavelength: float = DEFAULT_ROUGH_WAVELENGTH,
                 slope_degrees: float = DEFAULT_SLOPE_DEGREES, textured: bool = False) -> Ground:
    """Load the ground into ``client``: PyBullet's plane (flat), the plane tilted (slope), or
    the plane with a heightfield patch on it (rough, drawn from ``rng``). ``textured``: give
    the patch the plane's checker texture, so that its facets show in frames (rendering only)."""
    c = {"physicsClientId": client}
    plane_urdf = pybullet_data.getDataPath() + "/plane.urdf"
    if kind == "flat":
        return Ground((p.loadURDF(plane_urdf, **c),), kind)
    if kind == "slope":
        # Tilt about y by minus the angle: a positive slope rises along +x.
        tilt = p.getQuaternionFromEuler([0.0, -math.radians(slope_degrees), 0.0])
        return Ground((p.loadURDF(plane_urdf, baseOrientation=tilt, **c),), kind, slope_degrees)
    if kind == "rough":
        if rng is None:
            raise ValueError("rough ground is drawn from a generator: pass rng")
        heights, xs = rough_heights(rng, amplitude, wavelength)
        step = float(xs[1] - xs[0])
        shape = p.createCollisionShape(p.GEOM_HEIGHTFIELD, meshScale=[step, step, 1.0],
                                       heightfieldData=heights.ravel().tolist(), numHeightfieldRows=len(xs),
                                       numHeightfieldColumns=len(xs), **c)
        # Bullet centres a heightfield on the middle of its height range.
        body = p.createMultiBody(0, shape, basePosition=[0.0, 0.0, float(heights.max() + heights.min()) / 2], **c)
        if textured:
            texture = p.loadTexture(pybullet_data.getDataPath() + "/checker_blue.png", **c)
            p.changeVisualShape(body, -1, textureUniqueId=texture, rgbaColor=[1.0, 1.0, 1.0, 1.0], **c)
        beyond = p.loadURDF(plane_urdf, **c)
        return Ground((body, beyond), kind, heights=heights, xs=xs)
    raise ValueError(f"terrain must be one of {TERRAINS}; got {kind!r}")
