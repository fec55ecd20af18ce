"""The muscle body of the MuJoCo twin: ``engine="mujoco", actuation="muscle"`` (§4).

The paper (§4): real muscles "exert a linear force pulling the points of muscle attachment
together, rather than directly applying torque at the joint". This module adds to the MJCF of
:func:`~.anthropometry.build_mjcf` (the same capsules, masses and joints) what MuJoCo needs
for that, and nothing of a muscle model of our own: MuJoCo's ``muscle`` actuators (its
Hill-type model: activation dynamics, force-length and force-velocity curves, the model
MyoSuite's musculoskeletal bodies run on) on spatial tendons between sites.

**Muscles** (:data:`MUSCLES`, 46): an antagonist pair for every one of the 20 degrees of
freedom, 40 muscles of one joint axis each, named after the human muscles that do the same work
(``left_vasti`` extends the left knee, ``left_biceps_femoris_short`` flexes it; on the mid-line
joints, ``rectus_abdominis`` / ``erector_spinae`` and the right / left ``obliques`` and
``scalenes``), and the leg's three biarticular muscles on each side (:data:`BIARTICULAR`, as
OpenSim's gait2392 has them): ``rectus_femoris`` (hip flexion and knee extension),
``hamstrings`` (semimembranosus, semitendinosus and the biceps femoris's long head: hip
extension and knee flexion) and ``gastrocnemius`` (knee flexion and ankle plantarflexion). The
arms' biarticular muscles (the biceps's and triceps's long heads) are left out: the model the
forces come from has no arms, a stated simplification.

**Geometry**: a muscle of a joint axis ``a`` runs from an origin site on the parent segment,
``L_origin`` up it from the joint, to an insertion site on the child, ``L_insertion`` down it,
both ``r`` off the limb's axis on the side ``d = ±(a x u)`` (``u`` the child's direction from
the joint), so that pulling the two together turns the joint the muscle's way; between them
the tendon wraps over a cylinder of radius 0.6 ``r`` on the joint axis (its side chosen by a
side site), which keeps the moment arm at least 0.6 ``r`` at every angle instead of letting
the straight line cross the joint. At the standing pose the moment arm is ``r``
(:data:`JOINT_GEOMETRY`: ``r`` is the child segment's capsule radius, the muscle on the skin,
within the 2 to 7 cm of human moment arms). Two amendments, each measured by sweeping every
joint over its range: four muscles that pass over the outside of a deep bend also run through a
via site at the joint (:data:`VIA_MUSCLES`), and pectoralis major starts at the sternum
(:data:`ORIGIN_OFFSETS`); :func:`standing_moment_arms` measures every muscle's arm. A
biarticular muscle runs over its two joints as the monoarticular muscle of the same sense does
at each: the proximal joint's origin, over that joint's cylinder (and via site), down the middle
segment at that joint's ``r`` to above the distal joint, at the distal joint's ``r``, over its
cylinder (and via site) to its insertion; standing, its moment arm at each joint is that joint's
``r`` (:func:`second_moment_arms` measures the distal one).

**Forces** (:mod:`.muscle_strength`): each muscle's peak isometric force, by default from
OpenSim's gait2392 model (Delp et al. 1990), its muscles that do our muscle's work summed
(``vasti`` = ``vas_med + vas_int + vas_lat``) and scaled to our 70 kg body by mass^(2/3); the
muscles that model lacks (arms, neck, rectus abdominis) keep ``F = T / r``, the peak joint torque
``T`` they must make at the standing pose over their moment arm there (``T`` the env's
``joint_strength``; with ``joint_strength="human"`` each direction's own human peak,
:data:`~.human_strength.HUMAN_PEAK_TORQUES`). ``muscle_forces="joint_strength"`` derives every
force so (a biarticular muscle taking its gait2392 share of each joint direction it spans), so
that the muscle body is as strong as the torque body joint by joint at the standing pose;
``muscle_forces={name: N}`` overrides single muscles.

**Fibre lengths** (:mod:`.muscle_fibres`, ``muscle_fibres=``): MuJoCo's muscle takes no fibre
length; it derives its optimal length ``L0`` from the actuator's length range and operating
range. By default (``"myoleg"``) each leg muscle takes MyoSuite's MyoLeg fitted operating range
and force-length curves over our tendon's swept range, the trunk, arms and neck keeping the
swept lengths; ``"swept"`` (the body's first lengths) maps every tendon's range swept over its
joint's limits (a biarticular muscle's: both joints' together, :func:`length_ranges`) to 0.75
to 1.05 ``L0`` (MuJoCo's default ``range``, :data:`FIBRE_RANGE`); ``"gait2392"`` takes OpenSim's
gait2392 fibre and tendon slack lengths, scaled to our tendons by OpenSim's rule
(:mod:`.muscle_fibres` says how, what each does to the body, why ``"myoleg"`` is the default
and why gait2392's is not). Activation and deactivation
time constants are MuJoCo's defaults, 10 and 40 ms (after Millard et al. 2013, whom MuJoCo's
documentation cites); the maximal shortening velocity is 10 ``L0``/s (F. E. Zajac, "Muscle and tendon:
properties, models, scaling, and application to biomechanics and motor control", *Crit. Rev.
Biomed. Eng.* 17 (1989) 359-411), not MuJoCo's default 1.5.

**Metabolic energy** (:func:`metabolic_power`): A. E. Minetti and R. McN. Alexander, "A theory
of metabolic costs for bipedal gaits", *J. Theor. Biol.* 186 (1997) 467-476: a muscle of
activation ``a``, peak force ``F`` and maximal shortening speed ``v_max`` (m/s) shortening at
``v`` costs ``a F v_max phi(v / v_max)`` W with::

    phi(x) = (0.054 + 0.506 x + 2.46 x^2) / (1 - 1.13 x + 12.8 x^2 - 1.64 x^3)

an isometric muscle 5.4 % of ``F v_max``; a lengthening one is charged as an isometric one
(``x`` clipped to [0, 1]: the theory is for shortening; ours, stated).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .anthropometry import JOINTS, SEGMENTS, Joint, build_mjcf
from .body import MOTOR_NAMES, mirror_name

WRAP_FRACTION = 0.6
SIDE_FRACTION = 1.5
"""The wrapping cylinder's radius as a fraction of the site offset ``r``."""
ACTIVATION_TIME_CONSTANTS = (0.01, 0.04)
"""s, activation and deactivation (MuJoCo's muscle defaults, after Millard et al. 2013)."""
MAX_SHORTENING_VELOCITY = 10.0
"""L0 per second, the shortening speed at which a muscle's force falls to zero (Zajac 1989)."""
FIBRE_RANGE = (0.75, 1.05)
"""L0, the fibre's operating range over its joint's range under ``muscle_fibres="swept"`` (MuJoCo's
muscle default), and of the muscles a cited preset has no counterpart for."""

_NAMES = {  # motor (without side) -> (muscle turning it positive, muscle turning it negative)
    "waist_flexion": ("rectus_abdominis", "erector_spinae"),
    "waist_lateral": ("right_obliques", "left_obliques"),
    "neck_flexion": ("neck_flexors", "neck_extensors"),
    "neck_lateral": ("right_scalenes", "left_scalenes"),
    "shoulder_flexion": ("anterior_deltoid", "latissimus_dorsi"),
    "shoulder_abduction": ("middle_deltoid", "pectoralis_major"),
    "elbow_flexion": ("brachialis", "triceps"),
    "wrist_flexion": ("wrist_flexors", "wrist_extensors"),
    "hip_flexion": ("iliopsoas", "gluteus_maximus"),
    "hip_abduction": ("gluteus_medius", "adductors"),
    "knee_flexion": ("biceps_femoris_short", "vasti"),
    "ankle_dorsiflexion": ("tibialis_anterior", "soleus"),
}

BIARTICULAR: dict[str, tuple[tuple[str, int], tuple[str, int]]] = {
    "rectus_femoris": (("hip_flexion", 1), ("knee_flexion", -1)),
    "hamstrings": (("hip_flexion", -1), ("knee_flexion", 1)),
    "gastrocnemius": (("knee_flexion", 1), ("ankle_dorsiflexion", -1)),
}
"""The biarticular muscles of each leg (sideless name -> (motor, sign) at the proximal joint, then
at the distal one), as the OpenSim model the forces come from has them
(:mod:`.muscle_strength`: ``rect_fem``; ``semimem``, ``semiten`` and ``bifemlh``; ``med_gas``
and ``lat_gas``): rectus femoris flexes the hip and extends the knee, the hamstrings extend the
hip and flex the knee, gastrocnemius flexes the knee and plantarflexes the ankle. The arms' and
trunk's biarticular muscles (biceps and triceps' long heads, the wrist's long flexors) are left
out: that model has no arms, and no other cited table here gives their forces."""

BIARTICULAR_ANTAGONISTS = {"rectus_femoris": "hamstrings", "hamstrings": "rectus_femoris",
                           "gastrocnemius": "tibialis_anterior"}
"""The muscle that turns a biarticular muscle's joints the other way (sideless): rectus femoris
and the hamstrings are each other's at both joints; nothing in the human leg both extends the
knee and dorsiflexes the ankle, so gastrocnemius's is tibialis anterior, its antagonist at the
ankle, the joint where it does most of its work (ours: the §2.4 antisymmetry needs one)."""


@dataclass(frozen=True)
class JointGeometry:
    """Where a joint's muscles attach (m): ``r`` off the limb axis, ``origin`` up the parent and
    ``insertion`` down the child from the joint centre."""

    r: float
    origin: float
    insertion: float


JOINT_GEOMETRY: dict[str, JointGeometry] = {
    "waist": JointGeometry(0.10, 0.08, 0.15), "neck": JointGeometry(0.05, 0.10, 0.08),
    "shoulder": JointGeometry(SEGMENTS["left_upper_arm"].capsules[0].radius, 0.10, 0.12),
    "elbow": JointGeometry(SEGMENTS["left_forearm"].capsules[0].radius, 0.12, 0.08),
    "wrist": JointGeometry(SEGMENTS["left_hand"].capsules[0].radius, 0.10, 0.05),
    "hip": JointGeometry(SEGMENTS["left_thigh"].capsules[0].radius, 0.10, 0.15),
    "knee": JointGeometry(SEGMENTS["left_shank"].capsules[0].radius, 0.15, 0.12),
    "ankle": JointGeometry(SEGMENTS["left_shank"].capsules[0].radius, 0.15, 0.04),
}
"""Per joint (both sides alike): the site offset ``r`` (the child's capsule radius for the limbs;
the pelvis's 10 cm and the neck's 5 cm for the mid-line joints) and the attachment distances.
The foot's insertion is 4 cm below the ankle, on the instep and the heel."""


ORIGIN_OFFSETS: dict[str, tuple[float, float, float]] = {"pectoralis_major": (0.03, -0.15, -0.08)}
"""m from the joint centre, for the left side (the right mirrored): origins placed apart from the
rule above. Pectoralis major runs from the sternum, 15 cm medial of the shoulder and 8 cm below
it; at the rule's 4.5 cm it slipped over the top of the shoulder past 117 degrees of abduction."""


@dataclass(frozen=True)
class Muscle:
    """One muscle: its motor (the joint axis it turns), the way it turns it, and its attachment."""

    index: int
    """Position in the action vector (excitation) and MuJoCo's actuator index."""
    name: str
    motor: str
    """The motor table's degree of freedom this muscle turns (a biarticular muscle's proximal one;
    :attr:`second` is the other)."""
    sign: int
    """+1 if pulling turns the motor's angle positive (flexion, abduction, ...), -1 if negative."""
    parent: str
    """The segment of the origin."""
    child: str
    """The segment of the insertion (a biarticular muscle's: below its distal joint)."""
    origin: tuple[float, float, float]
    """The origin site in the parent segment's frame (m)."""
    insertion: tuple[float, float, float]
    """The insertion site in the child segment's frame (m; at the joint centre's frame)."""
    moment_arm: float
    """m, the geometry's ``r`` (the moment arm at the standing pose, but for :data:`ORIGIN_OFFSETS`'
    muscles: :func:`standing_moment_arms` measures every one)."""
    side: tuple[float, float, float]
    """Unit vector ``d``: the side of the joint axis the muscle runs on (frames aligned at the standing pose)."""
    mirror: str
    """Name of the left/right partner (the mid-line muscles of a lateral bend swap sides too)."""
    antagonist: str = ""
    """Name of the muscle on this side that turns this one's joint the other way (a biarticular
    muscle's: :data:`BIARTICULAR_ANTAGONISTS`)."""
    second: Span | None = None
    """A biarticular muscle's second (distal) joint axis; None for a muscle of one joint axis."""

    @property
    def spans(self) -> tuple[tuple[str, int], ...]:
        """(motor, sign) of every joint axis the muscle crosses: one, or two (biarticular)."""
        return ((self.motor, self.sign),) + (() if self.second is None else ((self.second.motor, self.second.sign),))


@dataclass(frozen=True)
class Span:
    """A biarticular muscle's second joint axis: the motor, the way pulling turns it, and the rule's
    ``r`` there (m, the moment arm at the standing pose)."""

    motor: str
    sign: int
    moment_arm: float


def _axis_frame(motor: str) -> tuple[Joint, np.ndarray, np.ndarray, np.ndarray]:
    """The joint of ``motor``, its centre (parent frame), axis, and the child's direction ``u``."""
    for joint in JOINTS:
        for ax in joint.axes:
            if ax.name == motor:
                kind = joint.name.split("_", 1)[-1]
                u = np.array((0.0, 0.0, 1.0)) if kind in ("waist", "neck") else np.array((0.0, 0.0, -1.0))
                return joint, np.array(joint.origin), np.array(ax.axis), u
    raise KeyError(motor)


def _side(axis: np.ndarray, u: np.ndarray, sign: int) -> np.ndarray:
    d = np.cross(axis, u)
    return sign * d / np.linalg.norm(d)


def _t(v: np.ndarray) -> tuple[float, float, float]:
    return tuple(float(x) for x in v)  # type: ignore[return-value]


def _muscles() -> tuple[Muscle, ...]:
    out: list[Muscle] = []
    for joint in JOINTS:
        kind = joint.name.split("_", 1)[-1]
        g = JOINT_GEOMETRY[kind]
        side = joint.name.split("_")[0] + "_" if joint.name.startswith(("left_", "right_")) else ""
        u = np.array((0.0, 0.0, 1.0)) if kind in ("waist", "neck") else np.array((0.0, 0.0, -1.0))
        J = np.array(joint.origin)
        for ax in joint.axes:
            a = np.array(ax.axis)
            names = _NAMES[ax.name[len(side):]]
            for sign, name in zip((1, -1), names):
                d = _side(a, u, sign)
                origin = J - g.origin * u + g.r * d
                if name in ORIGIN_OFFSETS:  # a muscle whose origin is far from its joint's axis
                    origin = J + np.array(ORIGIN_OFFSETS[name]) * (1.0, 1.0 if side != "right_" else -1.0, 1.0)
                insertion = g.insertion * u + g.r * d
                full = side + name
                antagonist = side + names[0 if sign < 0 else 1]
                out.append(Muscle(len(out), full, ax.name, sign, joint.parent, joint.child, _t(origin),
                                  _t(insertion), g.r, _t(d), mirror_name(full), antagonist))
    for side in ("left_", "right_"):
        for name, ((motor1, sign1), (motor2, sign2)) in BIARTICULAR.items():
            joint1, J1, a1, u = _axis_frame(side + motor1)
            joint2, _, a2, _ = _axis_frame(side + motor2)
            g1, g2 = (JOINT_GEOMETRY[j.name.split("_", 1)[-1]] for j in (joint1, joint2))
            d1, d2 = _side(a1, u, sign1), _side(a2, u, sign2)
            if not np.allclose(d1, d2):  # the table's senses put the muscle on one side of the limb at both joints
                raise ValueError(f"BIARTICULAR[{name!r}]: its two joints' senses are on opposite sides of the limb")
            # the origin is the proximal joint's muscle's of the same sign, the insertion the distal one's
            origin, insertion = J1 - g1.origin * u + g1.r * d1, g2.insertion * u + g2.r * d2
            full = side + name
            out.append(Muscle(len(out), full, side + motor1, sign1, joint1.parent, joint2.child, _t(origin),
                              _t(insertion), g1.r, _t(d1), mirror_name(full), side + BIARTICULAR_ANTAGONISTS[name],
                              Span(side + motor2, sign2, g2.r)))
    return tuple(out)


MUSCLES: tuple[Muscle, ...] = _muscles()
MUSCLE_NAMES: tuple[str, ...] = tuple(m.name for m in MUSCLES)
NUM_MUSCLES = len(MUSCLES)
MUSCLE_MIRROR_INDEX = np.array([MUSCLE_NAMES.index(m.mirror) for m in MUSCLES])
"""For excitations ``e``, ``e[MUSCLE_MIRROR_INDEX]`` drives the mirror image of the motion ``e`` drives."""
MUSCLE_ANTAGONIST_INDEX = np.array([MUSCLE_NAMES.index(m.antagonist) for m in MUSCLES])
"""Each muscle's antagonist on its own side (:attr:`Muscle.antagonist`), muscle order."""
BIARTICULAR_NAMES: tuple[str, ...] = tuple(m.name for m in MUSCLES if m.second is not None)
MUSCLE_SET = f"{NUM_MUSCLES} muscles, {len(BIARTICULAR_NAMES)} biarticular"
"""The muscle body's name in a ``best.json`` (:mod:`.body_record`): a controller of the 40
monoarticular muscles before the biarticular ones (no such entry) is refused by it."""


def _f(*xs: float) -> str:
    return " ".join(f"{x:.6g}" for x in xs)


_VIA = ("latissimus_dorsi", "triceps", "gluteus_maximus", "vasti")
VIA_MUSCLES: dict[str, tuple[str, ...]] = {
    "chosen": tuple(f"{side}_{name}" for side in ("left", "right") for name in _VIA), "none": (), "all": MUSCLE_NAMES}
"""Muscles whose tendon also runs through a via site on the child at the joint's level, ``r`` off
its axis (a pulley, as the patella is the vasti's): the ones that pass over the outside of a
deep bend (triceps at elbow flexion, vasti at knee flexion, gluteus maximus at hip flexion,
latissimus dorsi at shoulder flexion). Without it their straight line slipped to the inside of
the bend past 110 to 120 degrees, and pulling bent the joint further; with it they keep their
sign over the whole range. Chosen by sweeping every joint (``"none"`` and ``"all"`` are the two
sweeps' geometries): for every other muscle the via site made the range of the right sign
shorter. What remains: a muscle at the far end of its own shortening (inside the bend) may
change sign in the last 30 to 60 degrees of a joint's range (the deltoids past 137 degrees of
shoulder flexion or abduction, brachialis and biceps femoris's short head past 137 and 140 degrees, iliopsoas at
118 degrees of hip flexion), where soft tissue stops a human's limb; ``tests/test_muscles.py`` checks the sign over each joint's middle."""


def _geometry_xml(via_set: str = "chosen") -> tuple[dict[str, list[str]], list[str]]:
    """The sites and wrapping cylinders per body, and the spatial tendons, of every muscle."""
    extras: dict[str, list[str]] = {}
    tendons: list[str] = []
    axis_index = {ax.name: (joint, k) for joint in JOINTS for k, ax in enumerate(joint.axes)}
    vias = VIA_MUSCLES.get(via_set, ())
    by_span = {(m.motor, m.sign): m.name for m in MUSCLES if m.second is None}

    def add(host: str, line: str) -> None:
        extras.setdefault(host, []).append(line)

    def over(motor: str, side_dir: tuple[float, float, float], r: float, site: str, via: bool) -> str:
        """The wrapping cylinder of ``motor`` (made once), a side site, and a via site: the path's middle."""
        joint, k = axis_index[motor]
        axis = np.array(joint.axes[k].axis)
        # A hinge-2's first axis is fixed in the parent, its second in the child: the cylinder goes there.
        in_child = joint.kind == "hinge-2" and k == 1
        host = joint.child if in_child else joint.parent
        centre = np.zeros(3) if in_child else np.array(joint.origin)
        wrap = f"{motor}_wrap"
        if not any(wrap in line for line in extras.get(host, [])):
            ends = np.concatenate([centre - 0.02 * axis, centre + 0.02 * axis])
            add(host, f'<geom name="{wrap}" type="cylinder" size="{WRAP_FRACTION * r:.6g}" fromto="{_f(*ends)}" '
                      'contype="0" conaffinity="0" group="3" mass="0" rgba="0.8 0.3 0.3 0.3"/>')
        add(host, f'<site name="{site}_side" pos="{_f(*(centre + SIDE_FRACTION * r * np.array(side_dir)))}" '
                  'size="0.005" group="3"/>')
        path = f'<geom geom="{wrap}" sidesite="{site}_side"/>'
        if via:
            add(joint.child, f'<site name="{site}_via" pos="{_f(*(r * np.array(side_dir)))}" size="0.005" group="3"/>')
            path += f'<site site="{site}_via"/>'
        return path

    for m in MUSCLES:
        add(m.parent, f'<site name="{m.name}_origin" pos="{_f(*m.origin)}" size="0.01" group="3"/>')
        add(m.child, f'<site name="{m.name}_insertion" pos="{_f(*m.insertion)}" size="0.01" group="3"/>')
        if m.second is None:
            middle = over(m.motor, m.side, m.moment_arm, m.name, m.name in vias)
        else:  # over the proximal joint as its muscle of the same sign, then the distal one as its own
            first, _ = axis_index[m.motor]
            second, _ = axis_index[m.second.motor]
            d, u = np.array(m.side), np.array((0.0, 0.0, -1.0))
            g1, g2 = (JOINT_GEOMETRY[j.name.split("_", 1)[-1]] for j in (first, second))
            below = g1.insertion * u + m.moment_arm * d  # on the segment between the joints
            above = np.array(second.origin) - g2.origin * u + m.second.moment_arm * d
            add(first.child, f'<site name="{m.name}_below" pos="{_f(*below)}" size="0.005" group="3"/>')
            add(first.child, f'<site name="{m.name}_above" pos="{_f(*above)}" size="0.005" group="3"/>')
            middle = (over(m.motor, m.side, m.moment_arm, m.name, by_span[m.motor, m.sign] in vias)
                      + f'<site site="{m.name}_below"/><site site="{m.name}_above"/>'
                      + over(m.second.motor, m.side, m.second.moment_arm, f"{m.name}_distal",
                             by_span[m.second.motor, m.second.sign] in vias))
        tendons.append(f'<spatial name="{m.name}" width="0.006" rgba="0.7 0.1 0.1 1">'
                       f'<site site="{m.name}_origin"/>{middle}<site site="{m.name}_insertion"/></spatial>')
    return extras, tendons


def geometry_mjcf(via_set: str = "chosen") -> str:
    """The body's MJCF with every muscle's sites, wrapping cylinder and tendon, and the torque
    motors still in place (no muscle actuators yet): what :func:`length_ranges` sweeps."""
    extras, tendons = _geometry_xml(via_set)
    return build_mjcf(extras, tendons)


@functools.lru_cache(maxsize=1)
def _sweep() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The tendons' length ranges, standing moment arms (about the first joint axis, then the
    second: NaN for a muscle of one) and standing lengths, from :func:`geometry_mjcf`."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(geometry_mjcf())
    data = mujoco.MjData(model)
    ranges, arms, second_arms = np.zeros((NUM_MUSCLES, 2)), np.zeros(NUM_MUSCLES), np.full(NUM_MUSCLES, np.nan)
    data.qpos[:] = model.qpos0
    mujoco.mj_fwdPosition(model, data)
    standing = np.array(data.ten_length[:NUM_MUSCLES], dtype=np.float64)

    def lengths(m: Muscle, angles: dict[str, float]) -> float:
        data.qpos[:] = model.qpos0
        for motor, q in angles.items():
            data.qpos[model.jnt_qposadr[model.joint(motor).id]] = q
        mujoco.mj_fwdPosition(model, data)
        return float(data.ten_length[m.index])

    def grid(motor: str) -> np.ndarray:
        lo, hi = model.jnt_range[model.joint(motor).id]
        return np.linspace(lo, hi, 41)

    for m in MUSCLES:
        if m.second is None:
            swept = [lengths(m, {m.motor: q}) for q in grid(m.motor)]
        else:  # both joints over their ranges together
            swept = [lengths(m, {m.motor: q1, m.second.motor: q2}) for q1 in grid(m.motor)
                     for q2 in grid(m.second.motor)]
        ranges[m.index] = min(swept), max(swept)
        for (motor, sign), out in zip(m.spans, (arms, second_arms)):
            out[m.index] = -sign * (lengths(m, {motor: 1e-6}) - lengths(m, {motor: -1e-6})) / 2e-6
    for a in (ranges, arms, second_arms, standing):
        a.flags.writeable = False
    return ranges, arms, second_arms, standing


def length_ranges() -> np.ndarray:
    """(muscles, 2) each tendon's shortest and longest length (m) as its own joint axis is swept
    over its limits (41 angles; a biarticular muscle's two axes together, 41 x 41; every other
    joint at 0): the length range MuJoCo's muscle maps to :data:`FIBRE_RANGE`. Computed once per
    process from :func:`geometry_mjcf`."""
    return _sweep()[0]


def standing_moment_arms() -> np.ndarray:
    """(muscles,) m, each muscle's moment arm about its own (a biarticular muscle's first) joint
    axis at the standing pose, measured on :func:`geometry_mjcf` (the rule's ``r``, or another
    for :data:`ORIGIN_OFFSETS`' muscles), positive when pulling turns it the muscle's way."""
    return _sweep()[1]


def second_moment_arms() -> np.ndarray:
    """(muscles,) m, a biarticular muscle's moment arm about its second joint axis at the standing
    pose (as :func:`standing_moment_arms`), NaN for the muscles of one joint axis."""
    return _sweep()[2]


def standing_lengths() -> np.ndarray:
    """(muscles,) m, each tendon's length (origin to insertion over its path) at the standing
    pose, every joint at 0, measured on :func:`geometry_mjcf`."""
    return _sweep()[3]


def optimal_lengths(ranges: np.ndarray | None = None) -> np.ndarray:
    """(muscles,) MuJoCo's L0 (m) of each muscle under ``muscle_fibres="swept"``: its length range
    over :data:`FIBRE_RANGE`'s span (:mod:`.muscle_fibres` has every preset's)."""
    r = length_ranges() if ranges is None else ranges
    return (r[:, 1] - r[:, 0]) / (FIBRE_RANGE[1] - FIBRE_RANGE[0])


def muscle_mjcf(forces: Sequence[float], lengthranges: np.ndarray | None = None,
                fibre_ranges: np.ndarray | None = None, curves: np.ndarray | None = None) -> str:
    """The muscle body's MJCF: :func:`geometry_mjcf` with a MuJoCo ``muscle`` actuator on each
    tendon (peak isometric force ``forces[i]`` N, :data:`ACTIVATION_TIME_CONSTANTS`,
    :data:`MAX_SHORTENING_VELOCITY`) in place of the torque motors. Each actuator's
    ``lengthrange`` (m) is ``lengthranges[i]`` and its ``range`` (L0) ``fibre_ranges[i]``, so that
    its L0 is their spans' ratio (:mod:`.muscle_fibres`); by default the tendon's swept range
    and :data:`FIBRE_RANGE` (``muscle_fibres="swept"``). ``curves[i]``, if given, is its
    force-length curves' ``lmin``, ``lmax`` (L0) and ``fpmax`` (peak forces); else MuJoCo's
    defaults (0.5, 1.6, 1.3). Refused in one line: a ``range`` with ``range[0] < 0`` or
    ``range[0] >= range[1]`` and a ``lengthrange`` with ``lengthrange[0] >= lengthrange[1]``
    (MuJoCo 4.0.1 puts its default 0.75 in place of a negative ``range[0]`` without a word,
    measured)."""
    forces = np.asarray(forces, dtype=np.float64)
    if forces.shape != (NUM_MUSCLES,):
        raise ValueError(f"forces must hold one number per muscle, {NUM_MUSCLES}; got shape {forces.shape}")
    ranges = length_ranges() if lengthranges is None else np.asarray(lengthranges, dtype=np.float64)
    fibres = np.tile(FIBRE_RANGE, (NUM_MUSCLES, 1)) if fibre_ranges is None else np.asarray(fibre_ranges, np.float64)
    if ranges.shape != (NUM_MUSCLES, 2) or fibres.shape != (NUM_MUSCLES, 2):
        raise ValueError(f"lengthranges and fibre_ranges must hold two numbers per muscle, ({NUM_MUSCLES}, 2); "
                         f"got shapes {ranges.shape} and {fibres.shape}")
    bad_range = np.flatnonzero(~((fibres[:, 0] >= 0.0) & (fibres[:, 0] < fibres[:, 1])))
    if bad_range.size:  # MuJoCo would put its default 0.75 in place of a negative range[0] without a word
        i = int(bad_range[0])
        raise ValueError(f"fibre_ranges[{i}] ({MUSCLE_NAMES[i]}) must be a range (L0) with 0 <= range[0] < range[1]; "
                         f"got {tuple(float(x) for x in fibres[i])}")
    bad_length = np.flatnonzero(~(ranges[:, 0] < ranges[:, 1]))
    if bad_length.size:
        i = int(bad_length[0])
        raise ValueError(f"lengthranges[{i}] ({MUSCLE_NAMES[i]}) must be a length range (m) with "
                         f"lengthrange[0] < lengthrange[1]; got {tuple(float(x) for x in ranges[i])}")
    if curves is not None and np.shape(curves) != (NUM_MUSCLES, 3):
        raise ValueError(f"curves must hold lmin, lmax and fpmax per muscle, ({NUM_MUSCLES}, 3); "
                         f"got shape {np.shape(curves)}")

    def curve(i: int) -> str:
        if curves is None:
            return ""
        lmin, lmax, fpmax = (float(x) for x in curves[i])
        return f'lmin="{lmin!r}" lmax="{lmax!r}" fpmax="{fpmax!r}" '

    extras, tendons = _geometry_xml()
    actuators = [f'<muscle name="{m.name}" tendon="{m.name}" force="{float(forces[m.index])!r}" '
                 f'lengthrange="{float(ranges[m.index, 0])!r} {float(ranges[m.index, 1])!r}" '
                 f'range="{float(fibres[m.index, 0])!r} {float(fibres[m.index, 1])!r}" {curve(m.index)}'
                 f'timeconst="{_f(*ACTIVATION_TIME_CONSTANTS)}" vmax="{MAX_SHORTENING_VELOCITY:g}"/>'
                 for m in MUSCLES]
    return build_mjcf(extras, tendons, actuators)


def metabolic_power(activation: np.ndarray, velocity: np.ndarray, forces: np.ndarray,
                    max_speed: np.ndarray) -> float:
    """W, the whole body's metabolic power by Minetti & Alexander (1997) (module docstring):
    ``activation`` (0..1), tendon ``velocity`` (m/s, positive when lengthening, MuJoCo's sign),
    peak ``forces`` (N) and maximal shortening speeds ``max_speed`` (m/s), per muscle."""
    return float(metabolic_powers(np.asarray(activation)[None], np.asarray(velocity)[None], forces, max_speed)[0])


def metabolic_powers(activation: np.ndarray, velocity: np.ndarray, forces: np.ndarray,
                     max_speed: np.ndarray) -> np.ndarray:
    """W, :func:`metabolic_power` of each row of ``activation`` and ``velocity`` (``(steps,
    muscles)``: one row a physics step), in one pass over the rows: a row's value is the one
    :func:`metabolic_power` gives it alone, bit for bit (the same operations element by element,
    each row summed on its own)."""
    x = np.minimum(np.maximum(-velocity / max_speed, 0.0), 1.0)
    phi = (0.054 + 0.506 * x + 2.46 * x * x) / (1.0 - 1.13 * x + 12.8 * x * x - 1.64 * x * x * x)
    return np.sum(activation * forces * max_speed * phi, axis=1)
