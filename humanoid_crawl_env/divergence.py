"""When a simulated state is no body's state: the bounds that end an episode as diverged.

An integrator that blows up does not always reach NaN: MuJoCo's went to a distance of 5e24 m
at 60 Hz and 5e67 m at 120 Hz, still finite (``experiments/physics-rates/``), and a finite
absurd state would be tallied as a result. After every control step both engines check the
pelvis (the free base of the body) against the bounds here, and MuJoCo its own instability
warnings; the first step that fails ends the episode (``info["diverged"]``, in
:class:`~.env.HumanoidCrawlEnv`). Units: metres, seconds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

MAX_PELVIS_SPEED = 50.0
"""m/s, the fastest the pelvis may move, and, times the time since reset, the farthest it may
be from where it started. Four times a human sprinter's top speed (about 12.4 m/s), which a
body 1.75 m and 70 kg cannot exceed on its own: the gaits here cover under 1 m/s, a fall from
standing brings the pelvis to the ground at about 4 m/s, and the largest accepted push
(200 N·s, :data:`~.env.MAX_PUSH`) gives the body about 3 m/s and the pelvis it strikes up to
9 m/s for a moment (``experiments/push-bounds/``). Free fall would need 127 m to
reach it. What passes it is the integrator's doing; so is a pelvis farther from its start than
this speed could carry it (a jump of position with no speed, as a solver's penetration
recovery can make). One motion that obeys the physics does pass it: sliding down a steep slope
on friction below the slope's tangent (MuJoCo's limp body on a 30 degree downhill at friction
0 reaches 50 m/s at t = 10.2 s; PyBullet's stays under 16 m/s); that distance would be the
slope's, not the gait's, and is flagged too."""


def divergence_reason(position: Sequence[float], velocity: Sequence[float], start: Sequence[float],
                      time: float, engine_warning: str | None = None) -> str | None:
    """Why a pelvis at ``position`` (m, world axes) moving at ``velocity`` (m/s), ``time`` s
    after it stood at ``start`` (m), is no body's state, in one line ending "at t = ... s"; or
    None when it is sane.

    In this order: non-finite numbers, and the engine's own ``engine_warning`` that its state
    is unstable (e.g. ``"QACC unstable (mjWARN_BADQACC)"``), both named where both hold; a
    speed above :data:`MAX_PELVIS_SPEED`; a distance from the start above
    :data:`MAX_PELVIS_SPEED` x ``time``.
    """
    x, y, z = position
    vx, vy, vz = velocity
    finite = math.isfinite(x + y + z + vx + vy + vz)
    if not finite or engine_warning is not None:
        what = "; ".join(w for w in (None if finite else "non-finite pelvis state", engine_warning) if w)
        return f"{what} at t = {time:.2f} s"
    speed = math.sqrt(vx * vx + vy * vy + vz * vz)
    if speed > MAX_PELVIS_SPEED:
        return f"pelvis speed {speed:.4g} m/s above {MAX_PELVIS_SPEED:g} m/s at t = {time:.2f} s"
    dx, dy, dz = x - start[0], y - start[1], z - start[2]
    travelled = math.sqrt(dx * dx + dy * dy + dz * dz)
    if travelled > MAX_PELVIS_SPEED * time:
        return (f"pelvis {travelled:.4g} m from its start, beyond {MAX_PELVIS_SPEED:g} m/s x {time:.2f} s, "
                f"at t = {time:.2f} s")
    return None
