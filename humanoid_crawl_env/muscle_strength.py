"""The muscle body's peak isometric forces: ``muscle_forces=`` (§4: "different muscles vary greatly in strength").

Two presets (:data:`MUSCLE_FORCE_PRESETS`), and single muscles laid over the default:

- ``"gait2392"`` (the default): each leg and trunk muscle's peak isometric force from OpenSim's
  gait2392 model (S. L. Delp et al., "An interactive graphics-based model of the lower extremity
  to study orthopaedic surgical procedures", *IEEE Trans. Biomed. Eng.* 37 (1990) 757-767; the
  low back and its muscles after F. C. Anderson and M. G. Pandy, 1999 and 2001), its
  ``max_isometric_force`` values as the file holds them (:data:`GAIT2392_FORCES`): repository
  ``opensim-org/opensim-models``, file ``Models/Gait2392_Simbody/gait2392_thelen2003muscle.osim``,
  commit ``84b487c4e3245359a64381e01f01b9cf4772d457`` (the left and right sides there are equal).
  Each of our muscles stands for the model's muscles that do its work (:data:`GAIT2392_COUNTERPARTS`),
  their forces summed (``vasti`` = ``vas_med + vas_int + vas_lat``). **Scaled to our body** by
  ``(70 kg / 75.16 kg)^(2/3)`` = 0.954 (:data:`GAIT2392_SCALE`): the model's body is 75.16 kg (the
  sum of its segments' masses in that file), ours 70 kg (:mod:`.anthropometry`), and a
  muscle's force goes with its cross-section, which for bodies of one shape goes with
  mass^(2/3) (A. V. Hill, "The dimensions of animals and their muscular dynamics", *Sci. Prog.* 38
  (1950) 209-230); the heights (1.80 m there, 1.75 m here) give 0.945 by height^2, the same within 1 %.
  The model has no neck, arms or rectus abdominis: those muscles keep the joint-strength forces
  below, said per muscle by :func:`force_sources`.
- ``"joint_strength"``: the earlier derivation, ``F = T / r``, each muscle the peak joint torque
  ``T`` it must make at the standing pose over its moment arm there (``T`` the env's
  ``joint_strength``, or with ``joint_strength="human"`` each direction's human peak,
  :data:`~.human_strength.HUMAN_PEAK_TORQUES`). Where a biarticular muscle shares a joint
  direction, the torque is shared: the biarticular muscle takes its gait2392 share of the force of
  all the model's muscles that turn that joint that way (:func:`joint_strength_forces`; at the
  joint where that gives it the smaller force), and the monoarticular muscle makes the rest, so
  that at the standing pose each joint direction is exactly as strong as the torque motor.
- ``{muscle name: N}``: those muscles' forces laid over the default preset.

Why gait2392 is the default: the issue asks for forces "from a cited musculoskeletal model", and
only a muscle table distributes a joint's strength over its muscles as a body does (the soleus
four times tibialis anterior, the vasti twice the hamstrings' biarticular share at the knee);
``F = T / r`` makes every muscle of a joint direction as strong as the motor it stands in for.
Its cost, stated: with our moment arms (the capsule radii, 5 to 8 cm) the model's leg forces
make more torque than the human peaks of :mod:`.human_strength` (:func:`standing_torques`; the
table in ``docs/mujoco.md``): choose ``"joint_strength"`` to compare a muscle body torque for
torque with the torque bodies.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Union

import numpy as np

from .anthropometry import MASS_KG
from .body import MOTOR_NAMES
from .muscles import MUSCLE_NAMES, MUSCLES, NUM_MUSCLES, second_moment_arms, standing_moment_arms

ForceSpec = Union[None, str, Mapping[str, float]]
MUSCLE_FORCE_PRESETS = ("gait2392", "joint_strength")
"""The named force tables of ``muscle_forces=`` (module docstring)."""
DEFAULT_MUSCLE_FORCES = "gait2392"
"""The default preset (the module docstring says why)."""
MAX_MUSCLE_FORCE = 100_000.0
"""N, the largest accepted peak isometric force: 10x the strongest human muscle group (soleus and
vasti, about 4,000 to 6,000 N); a larger number is a typo."""

GAIT2392_SOURCE = ("OpenSim gait2392 (Delp et al. 1990), opensim-org/opensim-models "
                   "Models/Gait2392_Simbody/gait2392_thelen2003muscle.osim @ 84b487c4e324")
GAIT2392_MASS_KG = 75.16
"""kg, gait2392's body: the sum of its 12 segments' masses in the cited file."""
GAIT2392_SCALE = (MASS_KG / GAIT2392_MASS_KG) ** (2.0 / 3.0)
"""About 0.954: the model's forces to our 70 kg body, by mass^(2/3) (module docstring)."""

GAIT2392_FORCES: dict[str, float] = {
    "iliacus": 1073, "psoas": 1113,
    "glut_max1": 573, "glut_max2": 819, "glut_max3": 552,
    "glut_med1": 819, "glut_med2": 573, "glut_med3": 653, "glut_min1": 270, "glut_min2": 285, "glut_min3": 323,
    "add_long": 627, "add_brev": 429, "add_mag1": 381, "add_mag2": 343, "add_mag3": 488, "pect": 266,
    "rect_fem": 1169, "vas_med": 1294, "vas_int": 1365, "vas_lat": 1871,
    "semimem": 1288, "semiten": 410, "bifemlh": 896, "bifemsh": 804,
    "med_gas": 1558, "lat_gas": 683, "soleus": 3549, "tib_ant": 905,
    "ercspn": 2500, "intobl": 900, "extobl": 900,
}
"""N, ``max_isometric_force`` of one side's muscle (the ``_r`` and ``_l`` entries are equal) in
the cited file, for the muscles that have a counterpart here."""

GAIT2392_COUNTERPARTS: dict[str, tuple[str, ...]] = {
    "iliopsoas": ("iliacus", "psoas"),
    "gluteus_maximus": ("glut_max1", "glut_max2", "glut_max3"),
    "gluteus_medius": ("glut_med1", "glut_med2", "glut_med3", "glut_min1", "glut_min2", "glut_min3"),
    "adductors": ("add_long", "add_brev", "add_mag1", "add_mag2", "add_mag3", "pect"),
    "rectus_femoris": ("rect_fem",),
    "vasti": ("vas_med", "vas_int", "vas_lat"),
    "hamstrings": ("semimem", "semiten", "bifemlh"),
    "biceps_femoris_short": ("bifemsh",),
    "gastrocnemius": ("med_gas", "lat_gas"),
    "soleus": ("soleus",),
    "tibialis_anterior": ("tib_ant",),
    "erector_spinae": ("ercspn_r", "ercspn_l"),
    "right_obliques": ("intobl_r", "extobl_r"),
    "left_obliques": ("intobl_l", "extobl_l"),
}
"""Our muscle (the sideless name of a leg's, or a mid-line one) -> the gait2392 muscles it stands
for, summed: those whose main action at the standing pose is its work. The erector spinae is both
sides' (our waist has one extensor); each oblique is its side's internal and external oblique
(our lateral bend's muscle; gait2392 has no rectus abdominis). Left out, stated: gracilis,
sartorius and tensor fasciae latae (small biarticular hip and knee muscles not modelled here), the
deep hip rotators (``quad_fem``, ``gem``, ``peri``: rotation, a degree of freedom the body lacks),
and the muscles of the foot's inversion, eversion and toes (``tib_post``, ``per_brev``,
``per_long``, ``per_tert``, ``flex_dig``, ``flex_hal``, ``ext_dig``, ``ext_hal``), whose joints
the body lacks."""


def _model_force(name: str) -> float:
    return sum(GAIT2392_FORCES[k.removesuffix("_r").removesuffix("_l")] for k in name)


def gait2392_counterpart(muscle: str) -> tuple[str, ...] | None:
    """The gait2392 muscles one of ours stands for (:data:`GAIT2392_COUNTERPARTS`), by its full
    name (``"left_vasti"``, ``"erector_spinae"``): a leg muscle's under its sideless name, a
    mid-line one's under its own (the obliques are named with their side); None for the muscles
    the model lacks (arms, neck, rectus abdominis)."""
    if muscle in GAIT2392_COUNTERPARTS:  # the mid-line ones, named with their side
        return GAIT2392_COUNTERPARTS[muscle]
    sideless = muscle.split("_", 1)[1] if muscle.startswith(("left_", "right_")) else muscle
    return GAIT2392_COUNTERPARTS.get(sideless)


def gait2392_forces() -> np.ndarray:
    """(muscles,) N, each muscle's gait2392 force summed over its counterparts and scaled by
    :data:`GAIT2392_SCALE`; NaN for the muscles the model lacks."""
    return np.array([np.nan if (c := gait2392_counterpart(m.name)) is None else _model_force(c) * GAIT2392_SCALE
                     for m in MUSCLES])


def direction_torques(strength: np.ndarray, human: bool) -> dict[tuple[str, int], float]:
    """N·m per joint direction (motor, sign): the motor's ``strength`` (N·m, motor order), or with
    ``human`` that direction's human peak (:mod:`.human_strength`)."""
    if human:
        from .human_strength import HUMAN_PEAK_TORQUES

        return {(motor, sign): (HUMAN_PEAK_TORQUES[motor].positive if sign > 0 else HUMAN_PEAK_TORQUES[motor].negative)
                for motor in MOTOR_NAMES for sign in (1, -1)}
    return {(motor, sign): float(strength[i]) for i, motor in enumerate(MOTOR_NAMES) for sign in (1, -1)}


def joint_strength_forces(strength: np.ndarray, human: bool) -> np.ndarray:
    """(muscles,) N, the ``"joint_strength"`` preset: ``F = T / r`` at the standing pose, the
    torque of a joint direction a biarticular muscle shares split by gait2392's forces (module
    docstring). A biarticular muscle ``b`` takes ``min_j s_bj T_j / r_bj`` over its two joint
    directions ``j``, ``s_bj`` its gait2392 force over that of all the model's muscles (mapped
    here) turning ``j`` that way; the monoarticular muscle of ``j`` makes ``T_j`` less the
    biarticular muscles' torques there, over its own arm."""
    torques = direction_torques(strength, human)
    arms, second = standing_moment_arms(), second_moment_arms()
    model = gait2392_forces()
    spanning: dict[tuple[str, int], list[int]] = {}
    for m in MUSCLES:
        for span in m.spans:
            spanning.setdefault(span, []).append(m.index)
    forces = np.zeros(NUM_MUSCLES)
    torque_left = dict(torques)
    for m in MUSCLES:
        if m.second is None:
            continue
        candidates = []
        for span, arm in zip(m.spans, (arms[m.index], second[m.index])):
            share = model[m.index] / sum(model[i] for i in spanning[span])
            candidates.append(share * torques[span] / arm)
        forces[m.index] = min(candidates)
        for span, arm in zip(m.spans, (arms[m.index], second[m.index])):
            torque_left[span] -= forces[m.index] * arm
    for m in MUSCLES:
        if m.second is None:
            forces[m.index] = torque_left[m.motor, m.sign] / arms[m.index]
    return forces


def force_sources(spec: ForceSpec = None) -> list[str]:
    """Where each muscle's force comes from under ``spec`` (muscle order), one line each."""
    preset, overrides = _parse(spec)
    out = []
    for m in MUSCLES:
        counterpart = gait2392_counterpart(m.name)
        if m.name in overrides:
            out.append("muscle_forces override")
        elif preset == "gait2392" and counterpart is not None:
            out.append(f"gait2392 {' + '.join(counterpart)}, x {GAIT2392_SCALE:.3f}")
        elif m.second is not None:
            out.append("joint strength shared by gait2392's forces, over the moment arm")
        else:
            out.append("joint strength over the moment arm" + ("" if preset == "joint_strength" else
                                                                " (no gait2392 counterpart)"))
    return out


def _parse(spec: Any) -> tuple[str, dict[str, float]]:
    """(preset, overrides) of a ``muscle_forces`` value, or one line naming the accepted values."""
    if spec is None:
        return DEFAULT_MUSCLE_FORCES, {}
    if isinstance(spec, str):
        if spec not in MUSCLE_FORCE_PRESETS:
            raise ValueError(f"muscle_forces must be None, one of {', '.join(map(repr, MUSCLE_FORCE_PRESETS))} "
                             f"or {{muscle name: N}}; got {spec!r}")
        return spec, {}
    if not isinstance(spec, Mapping):
        raise ValueError(f"muscle_forces must be None, one of {', '.join(map(repr, MUSCLE_FORCE_PRESETS))} "
                         f"or {{muscle name: N}}; got {spec!r}")
    for name, value in spec.items():
        if name not in MUSCLE_NAMES:
            raise ValueError(f"muscle_forces: unknown muscle {name!r}; the model's muscles: {', '.join(MUSCLE_NAMES)}")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                math.isfinite(value) and 0 <= value <= MAX_MUSCLE_FORCE):
            raise ValueError(f"muscle_forces[{name!r}] must be a number of N in [0, {MAX_MUSCLE_FORCE:g}]; got {value!r}")
    return DEFAULT_MUSCLE_FORCES, {name: float(value) for name, value in spec.items()}


def muscle_peak_forces(strength: np.ndarray, human: bool, spec: ForceSpec = None) -> np.ndarray:
    """(muscles,) N, every muscle's peak isometric force for the env keywords ``joint_strength``
    (``strength`` N·m per motor; ``human`` when it is ``"human"``) and ``muscle_forces`` =
    ``spec`` (module docstring). A bad ``spec`` is refused in one line naming the accepted values."""
    preset, overrides = _parse(spec)
    forces = joint_strength_forces(strength, human)
    if preset == "gait2392":
        model = gait2392_forces()
        forces = np.where(np.isnan(model), forces, model)
    for name, value in overrides.items():
        forces[MUSCLE_NAMES.index(name)] = value
    return forces


def standing_torques(forces: np.ndarray) -> dict[tuple[str, int], float]:
    """N·m per joint direction (motor, sign): what ``forces`` (N, muscle order) make at the standing
    pose, every muscle of that direction fully active at its peak force, over its moment arm."""
    arms, second = standing_moment_arms(), second_moment_arms()
    out: dict[tuple[str, int], float] = {}
    for m in MUSCLES:
        for span, arm in zip(m.spans, (arms[m.index], second[m.index])):
            out[span] = out.get(span, 0.0) + float(forces[m.index]) * float(arm)
    return out
