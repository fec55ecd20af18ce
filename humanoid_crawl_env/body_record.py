"""The body a controller was made for, as a ``best.json`` records it: actuation, strengths, springs.

A controller is a body's: an oscillator graph evolved on the 20 equal 50 N·m motors drives the
human-strength body or the muscles differently, or not at all (46 excitations are not 20
torques). :func:`body_record` is that body as plain JSON, from the env keywords alone (no
engine is opened), and :func:`body_mismatch` names what differs between two, so that a replay
on another body is refused by name instead of playing a gait that was never evolved there.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from .body import DEFAULT_STRENGTH, MOTOR_NAMES, strengths
from .joint_springs import joint_springs
from .muscle_fibres import fibre_optimal_lengths
from .muscle_strength import muscle_peak_forces
from .muscles import MUSCLE_NAMES, MUSCLE_SET

BODY_KEYS = ("actuation", "joint_strength", "joint_springs", "muscles", "muscle_forces", "muscle_fibres")
"""The env keywords that make the body (what :func:`body_record` records)."""


def body_record(env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The body of an env made with ``env_kwargs``: ``actuation``, per-motor ``joint_strength``
    (N·m, motor order), ``joint_springs`` (the keyword as given: None, ``"human"`` or the mapping)
    and, under muscles, ``muscles`` (:data:`~.muscles.MUSCLE_SET`, the muscle body's name: its
    count and how many are biarticular), per-muscle ``muscle_forces`` (N, muscle order) and
    ``muscle_fibres``, each muscle's optimal fibre length (m, muscle order, :mod:`.muscle_fibres`).
    Bad keywords raise the env's own one-line ``ValueError``."""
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


def _fibres(spec: Any) -> list[float]:
    return [round(float(x), 9) for x in fibre_optimal_lengths(spec)]


def body_mismatch(recorded: Mapping[str, Any], current: Mapping[str, Any]) -> str | None:
    """One line naming what differs between two :func:`body_record`'s (the first key that does),
    or None when they are the same body. A muscle body recorded before ``muscle_fibres`` existed
    (no such entry) had ``"swept"``'s fibres."""
    for key in BODY_KEYS:
        was, now = recorded.get(key), current.get(key)
        if key == "muscle_fibres" and was is None and recorded.get("actuation") == "muscle":
            was = _fibres("swept")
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
