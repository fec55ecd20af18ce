"""The body a controller was made for, as a ``best.json`` records it: actuation, strengths, springs.

A controller is a body's: an oscillator graph evolved on the 20 equal 50 N·m motors drives the
human-strength body or the muscles differently, or not at all (46 excitations are not 20
torques). :func:`body_record` is that body as plain JSON, from the env keywords alone (no
engine is opened), and :func:`body_mismatch` names what differs between two, so that a replay
on another body is refused by name instead of playing a gait that was never evolved there.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from .body import DEFAULT_STRENGTH, MOTOR_NAMES, strengths
from .joint_springs import joint_springs
from .muscle_fibres import mujoco_fibres
from .muscle_strength import muscle_peak_forces
from .muscles import MUSCLE_NAMES, MUSCLE_SET

BODY_KEYS = ("actuation", "joint_strength", "joint_springs", "muscles", "muscle_forces", "muscle_fibres")
"""The env keywords that make the body (what :func:`body_record` records)."""
FIBRE_PARAMETERS = ("lengthrange[0]", "lengthrange[1]", "range[0]", "range[1]", "lmin", "lmax", "fpmax")
"""What a ``best.json`` records of each muscle's fibre, in this order: the MuJoCo actuator's
``lengthrange`` (m), ``range`` (L0) and force-length curves' ``lmin``, ``lmax`` (L0) and
``fpmax`` (peak forces), :func:`~.muscle_fibres.mujoco_fibres`'s three (its ``L0`` is the
first two pairs' spans' ratio)."""


def body_record(env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The body of an env made with ``env_kwargs``: ``actuation``, per-motor ``joint_strength``
    (N·m, motor order), ``joint_springs`` (the keyword as given: None, ``"human"`` or the mapping)
    and, under muscles, ``muscles`` (:data:`~.muscles.MUSCLE_SET`, the muscle body's name: its
    count and how many are biarticular), per-muscle ``muscle_forces`` (N, muscle order) and
    ``muscle_fibres``, each muscle's fibre as MuJoCo gets it (muscle order; per muscle the seven
    numbers of :data:`FIBRE_PARAMETERS`, :mod:`.muscle_fibres`), so that an edit to any of them,
    not only to the optimal length, is a different body. Bad keywords raise the env's own
    one-line ``ValueError``."""
    actuation = env_kwargs.get("actuation", "torque")
    spec = env_kwargs.get("joint_strength", DEFAULT_STRENGTH)
    strength = strengths(spec)
    springs = joint_springs(env_kwargs.get("joint_springs"))
    record: dict[str, Any] = {"actuation": actuation, "joint_strength": [round(float(x), 9) for x in strength],
                              "joint_springs": None if springs is None else springs.description}
    if actuation == "muscle":
        human = isinstance(spec, str) and spec == "human"
        forces = muscle_peak_forces(strength, human, env_kwargs.get("muscle_forces"))
        record["muscles"] = MUSCLE_SET
        record["muscle_forces"] = [round(float(x), 6) for x in forces]
        record["muscle_fibres"] = _fibres(env_kwargs.get("muscle_fibres"))
    return record


def _fibres(spec: Any) -> list[list[float]]:
    lengthrange, fibres, curves = mujoco_fibres(spec)
    return [[round(float(x), 9) for x in (*lengthrange[i], *fibres[i], *curves[i])] for i in range(len(MUSCLE_NAMES))]


def _fibres_mismatch(was: Any, now: Any) -> str | None:
    """One line naming the first muscle and fibre parameter that differ, or None."""
    if isinstance(was, list) and was and not isinstance(was[0], list):  # each L0 alone (m), the first records
        now = [(a[1] - a[0]) / (a[3] - a[2]) for a in now]
        differ = [i for i, (a, b) in enumerate(zip(was, now)) if not math.isclose(a, b, rel_tol=1e-7)]
        if not differ and len(was) == len(now):
            return None
        return (f"muscle_fibres: the optimal fibre lengths differ at {len(differ)} of {len(was)} muscles "
                f"(first {MUSCLE_NAMES[differ[0]]}: {was[differ[0]]!r} m then, {round(now[differ[0]], 9)!r} m now)")
    if was == now:
        return None
    differ = [i for i, (a, b) in enumerate(zip(was, now)) if a != b]
    if len(was) != len(now) or not differ:
        return f"muscle_fibres has {len(was)} entries then, {len(now)} now"
    i = differ[0]
    k = next(k for k, (a, b) in enumerate(zip(was[i], now[i])) if a != b)
    return (f"muscle_fibres differs at {len(differ)} of {len(was)} muscles (first {MUSCLE_NAMES[i]}'s "
            f"{FIBRE_PARAMETERS[k]}: {was[i][k]!r} then, {now[i][k]!r} now)")


def body_mismatch(recorded: Mapping[str, Any], current: Mapping[str, Any]) -> str | None:
    """One line naming what differs between two :func:`body_record`'s (the first key that does),
    or None when they are the same body. A muscle body recorded before ``muscle_fibres`` existed
    (no such entry) had ``"swept"``'s fibres; one recorded with each muscle's optimal length
    alone (a flat list, m) is held to the optimal lengths now."""
    for key in BODY_KEYS:
        was, now = recorded.get(key), current.get(key)
        if key == "muscle_fibres" and was is None and recorded.get("actuation") == "muscle":
            if now is not None and now != _fibres("swept"):
                return ("muscle_fibres: it was made with the swept fibres (recorded before muscle_fibres= existed); "
                        "replay it with --env-kw muscle_fibres=swept")
            continue
        if key == "muscle_fibres" and was is not None and now is not None:
            message = _fibres_mismatch(was, now)
            if message is not None:
                return message
            continue
        if key == "actuation":
            was, now = was or "torque", now or "torque"
        if key == "muscles" and was is None and now is not None and recorded.get("actuation") == "muscle":
            return (f"muscles: it was made for the 40 monoarticular muscles (recorded before the biarticular "
                    f"ones), now {now!r}")
        if was != now:
            if isinstance(was, list) and isinstance(now, list) and len(was) == len(now):
                differ = [i for i, (a, b) in enumerate(zip(was, now)) if a != b]
                names = MOTOR_NAMES if key == "joint_strength" else MUSCLE_NAMES
                first = names[differ[0]] if len(names) == len(was) else f"entry {differ[0]}"
                return (f"{key} differs at {len(differ)} of {len(was)} entries (first {first}: "
                        f"{was[differ[0]]!r} then, {now[differ[0]]!r} now)")
            if isinstance(was, list) and isinstance(now, list):
                return f"{key} has {len(was)} entries then, {len(now)} now"
            return f"{key} was {was!r}, now {now!r}"
    return None
