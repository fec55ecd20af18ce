"""The muscle body's fibre lengths: ``muscle_fibres=`` (issue 49: "fibre lengths from a cited
musculoskeletal model ... scaled to our body").

MuJoCo's ``muscle`` has no fibre or tendon-slack parameter. It takes an actuator length range
``lengthrange`` (m) and an operating range ``range`` (in optimal lengths), and derives from them
(MuJoCo's ``mju_muscleGain``, ``engine_util_misc.c``)::

    L0 = (lengthrange[1] - lengthrange[0]) / (range[1] - range[0])      optimal fibre length, m
    L  = range[0] + (length - lengthrange[0]) / L0                      normalised fibre length

a rigid tendon taking the rest of the actuator's length (``length - L0 L``). The active
force-length curve is zero outside ``(lmin, lmax)`` = (0.5, 1.6) (:data:`FORCE_LENGTH_SUPPORT`,
MuJoCo's defaults), the passive force starts above ``L = 1``, and the maximal shortening speed
is ``vmax L0`` (:data:`~.muscles.MAX_SHORTENING_VELOCITY`, so the fibre length sets it too).

Three presets (:data:`MUSCLE_FIBRE_PRESETS`):

- ``"swept"`` (the geometric choice the body had first): each tendon's length range
  over its joints' limits (:func:`~.muscles.length_ranges`) mapped to MuJoCo's default operating
  range (0.75, 1.05) (:data:`~.muscles.FIBRE_RANGE`), so ``L0`` = swept span / 0.3 and every
  fibre stays where MuJoCo's active curve is 0.5 to 1 of its peak (0.5 at 0.75 ``L0``: the
  vasti and triceps standing, at the short end of their range) and the passive force at most
  2 % of it (at 1.05).
- ``"gait2392"``: each leg and trunk muscle's fibre from OpenSim's gait2392
  (:data:`GAIT2392_FIBRES`: ``optimal_fiber_length``, ``tendon_slack_length`` and
  ``pennation_angle_at_optimal`` as the file holds them; the file and commit the forces cite,
  :data:`~.muscle_strength.GAIT2392_SOURCE`), **scaled to our body by OpenSim's own rule**: its
  Scale tool multiplies a muscle's optimal fibre length and tendon slack length by one factor,
  the ratio of the muscle's path length after scaling to before (opensim-org/opensim-core,
  ``OpenSim/Actuators/Millard2012EquilibriumMuscle.cpp``, ``extendPostScale``), so the fibre keeps
  its share of the musculotendon length. Here that share is

      ``rho = L_opt cos(alpha) / (L_opt cos(alpha) + L_s)``

  (Zajac 1989: a musculotendon's length is ``L_s + L_M cos(alpha)``, the fibre's length along the
  tendon's line plus the tendon's; MuJoCo's fibre lies on the line, so it takes the along-line
  length), applied to our tendon's length at the standing pose ``l_stand``
  (:func:`~.muscles.standing_lengths`): ``L0 = rho l_stand``, and a rigid tendon of ``(1 - rho)
  l_stand`` takes the rest, so that **standing, every fibre is at its optimal length** (``L =
  1``; :data:`STANDING_FIBRE_LENGTH`: the pose the model's lengths are taken at, a stated
  assumption: gait2392 gives its lengths, not the pose at which its fibres are optimal). A muscle
  of ours standing for several of the model's (:data:`~.muscle_strength.GAIT2392_COUNTERPARTS`)
  takes their ``rho`` weighted by their peak isometric forces: the share of the strongest parts,
  whose force-length curves dominate the sum's, counts most. The muscles the model lacks (arms,
  neck, rectus abdominis) keep ``"swept"``'s lengths, said per muscle by :func:`fibre_sources`.
  The MJCF then has ``range`` = :data:`FORCE_LENGTH_SUPPORT` and ``lengthrange`` the tendon
  lengths at which the fibre is at those ends, ``l_stand + (range - 1) L0``: MuJoCo's L0 is then
  ``rho l_stand`` exactly, and its normalised length is ``1 + (length - l_stand) / L0`` at any
  angle, inside the support or not. (Not the swept ends as the length range: six of the leg's
  muscles would need a ``range[0]`` below 0 there, and MuJoCo 4.0.1 puts its default 0.75 in
  place of a negative ``range[0]`` without a word, measured.)
- ``"myoleg"`` (the default): each leg muscle's operating range and force-length curves from
  MyoSuite's MyoLeg (:mod:`.myoleg_ranges`: Rajagopal et al.'s 2016 OpenSim model converted to
  MuJoCo by MyoConverter, which fits each muscle's ``range``, ``lmin``, ``lmax`` and ``fpmax`` so
  that its force over the human joints' ranges is OpenSim's; the mean of the two legs' fits),
  force-weighted over a muscle's counterparts,
  **over our tendon's swept length range**: our fibre goes through the normalised lengths the
  fitted human fibre goes through as the joints sweep their ranges, on the same curves, whatever
  our tendons and moment arms; ``L0`` = swept span / the range's width (the leg's 6 to 31 cm). It is how
  a cited model's fibres are "scaled to our body" when the body's geometry is not the model's:
  the normalised excursion over a joint's range is kept, not the length. Stated: MyoLeg's ranges
  are over its own joint ranges (hip -30 to 120 degrees, as ours; knee 0 to 120, ours 150; ankle
  -40 to 30, ours -50 to 30), and its two legs' fits share their ``range`` but not their
  ``lmin``, ``lmax`` and ``fpmax`` (``bfsh``'s ``fpmax`` 1.58 right, 0.92 left; ``glmax3``'s
  ``lmin`` 0.82 and 0.32; ``addmagMid``'s ``fpmax`` 1.69 and 0.87): the fit's scatter, so the
  two sides' mean is taken (:mod:`.myoleg_ranges` says why; the right side's alone made
  ``biceps_femoris_short`` pull at 0.35 of its peak standing limp, 25 N·m at the knee). The
  trunk, arms and neck (which MyoLeg lacks) keep ``"swept"``'s lengths (23 to 87 cm).

**Why gait2392's lengths are not the default** (issue 49 asks for cited fibre lengths; they
break this body, measured by :func:`~.muscle_reach.reach` and tabulated in ``docs/mujoco.md``):
our tendons are short (attachments 4 to 15 cm from the joint) and rigid, with moment arms of 3 to 7.5 cm, so
the cited fibres, 3 to 18 cm, take a whole joint's excursion: over the joints' ranges 11 of the
13 leg and trunk muscles (per side) leave the force-length curve's support
(:func:`fibre_length_ranges`; the gastrocnemius's fibre would shorten to -2.6 ``L0``, the
vasti's stretch to 1.9). Shortened below 0.5 ``L0`` a fibre makes no active force; stretched
past 1 ``L0`` MuJoCo's passive force grows (0.65 of the peak force at 1.3, linearly on past
1.6), and the antagonists' passive forces stop the joints: on the hung body with a joint
direction's muscles fully excited, the hip flexes to 25 degrees of its 120, the knee to 36 of
150, the waist to 21 of 90 (``"swept"``: 119, 136, 90); in a crawl's posture, the hip to 43
degrees with the knee held at 90 and the knee to 79 with the hip at 90 (``"swept"``: 118 and
139). A crawl needs both past 90. The cause is the ratio of excursion to fibre: 120 degrees of
hip flexion over our 7.5 cm moment arm (the thigh's capsule radius) is 16 cm of tendon, 1.4 of
iliopsoas's 11 cm fibre, all of it taken by the fibre. What the cited lengths would need, left
for a later change: compliant tendons (MuJoCo's muscle has none), or moment arms measured from
the model's own muscle paths instead of the capsules' radii. ``"myoleg"`` keeps the range of
motion (hip 116 degrees, knee 135, waist 90; in the crawl's posture 114 and 138: these on
:func:`~.muscle_reach.reach`'s body, ``joint_strength=50`` and the default gait2392 forces),
every fibre inside its curve's support.

**Why ``"myoleg"`` is the default**: the issue asks for fibre lengths from a cited model, and of
the two cited ones only MyoLeg's keep the range of motion; the leg's fibres (``L0`` 6 to 31 cm)
are 0.8 to 3.8 times gait2392's (force-weighted ``optimal_fiber_length``, gastrocnemius 3.8,
iliopsoas 3.0: :func:`human_fibre_ratios`), where ``"swept"``'s span a whole tendon's range, 2.1
to 17 times (gastrocnemius 17.2, hamstrings 12.1), so the leg's maximal shortening speed and
metabolic scale come nearer a person's (the trunk's, arms' and neck's keep the swept lengths). No
committed result used the muscle body; ``experiments/four-bodies`` had not run when the default
changed (the CHANGELOG) and names its preset. ``"swept"`` keeps the body's first MJCF bit for bit.
"""

from __future__ import annotations

import math
from typing import Any, Optional

import numpy as np

from .muscle_strength import GAIT2392_FORCES, gait2392_counterpart
from .myoleg_ranges import myoleg_counterpart, myoleg_operating_ranges
from .muscles import FIBRE_RANGE, MUSCLES, NUM_MUSCLES, length_ranges, optimal_lengths, standing_lengths

FibreSpec = Optional[str]
MUSCLE_FIBRE_PRESETS = ("swept", "gait2392", "myoleg")
"""The named fibre-length rules of ``muscle_fibres=`` (module docstring)."""
DEFAULT_MUSCLE_FIBRES = "myoleg"
"""The default preset (the module docstring says why, and why gait2392's is not)."""
FORCE_LENGTH_SUPPORT = (0.5, 1.6)
"""L0, MuJoCo's muscle ``lmin`` and ``lmax`` (its defaults): the active force-length curve is zero
outside them."""
DEFAULT_PASSIVE_FORCE = 1.3
"""Peak forces, MuJoCo's muscle ``fpmax`` (its default): the passive force at ``(1 + lmax) / 2``."""
STANDING_FIBRE_LENGTH = 1.0
"""L0, every gait2392-scaled fibre's normalised length at the standing pose (module docstring)."""

GAIT2392_FIBRES: dict[str, tuple[float, float, float]] = {
    "iliacus": (0.1, 0.1, 0.12217305), "psoas": (0.1, 0.16, 0.13962634),
    "glut_max1": (0.142, 0.125, 0.08726646), "glut_max2": (0.147, 0.127, 0.0),
    "glut_max3": (0.144, 0.145, 0.08726646),
    "glut_med1": (0.0535, 0.078, 0.13962634), "glut_med2": (0.0845, 0.053, 0.0),
    "glut_med3": (0.0646, 0.053, 0.33161256), "glut_min1": (0.068, 0.016, 0.17453293),
    "glut_min2": (0.056, 0.026, 0.0), "glut_min3": (0.038, 0.051, 0.01745329),
    "add_long": (0.138, 0.11, 0.10471976), "add_brev": (0.133, 0.02, 0.0), "add_mag1": (0.087, 0.06, 0.08726646),
    "add_mag2": (0.121, 0.12, 0.05235988), "add_mag3": (0.131, 0.249, 0.08726646), "pect": (0.1, 0.033, 0.0),
    "rect_fem": (0.114, 0.31, 0.08726646),
    "vas_med": (0.089, 0.126, 0.08726646), "vas_int": (0.087, 0.136, 0.05235988),
    "vas_lat": (0.084, 0.157, 0.08726646),
    "semimem": (0.08, 0.359, 0.26179939), "semiten": (0.201, 0.2555, 0.08726646), "bifemlh": (0.109, 0.326, 0.0),
    "bifemsh": (0.173, 0.089, 0.40142573),
    "med_gas": (0.06, 0.39, 0.29670597), "lat_gas": (0.064, 0.38, 0.13962634),
    "soleus": (0.05, 0.25, 0.43633231), "tib_ant": (0.098, 0.223, 0.08726646),
    "ercspn": (0.12, 0.03, 0.0), "intobl": (0.1, 0.1, 0.0), "extobl": (0.12, 0.14, 0.0),
}
"""(``optimal_fiber_length`` m, ``tendon_slack_length`` m, ``pennation_angle_at_optimal`` rad) of
one side's muscle in the cited file (:data:`~.muscle_strength.GAIT2392_SOURCE`; the ``_r`` and
``_l`` entries are equal), for the muscles that have a counterpart here, as the file holds them
(rounded to 8 decimals where it prints 17 digits: ``0.053499999999999999`` is 0.0535)."""


def check_muscle_fibres(spec: Any) -> str:
    """The preset a ``muscle_fibres`` value names (None: :data:`DEFAULT_MUSCLE_FIBRES`), or one
    line naming the accepted values."""
    if spec is None:
        return DEFAULT_MUSCLE_FIBRES
    if not isinstance(spec, str) or spec not in MUSCLE_FIBRE_PRESETS:
        raise ValueError(f"muscle_fibres must be None or one of {', '.join(map(repr, MUSCLE_FIBRE_PRESETS))}; "
                         f"got {spec!r}")
    return spec


def _gait2392_counterparts() -> list[tuple[int, list[str], np.ndarray]]:
    """(muscle index, the gait2392 muscles it stands for, their peak isometric forces in N) for
    each muscle the model has a counterpart of: the weights of the force-weighted means below."""
    out = []
    for m in MUSCLES:
        names = gait2392_counterpart(m.name)
        if names is not None:
            keys = [k.removesuffix("_r").removesuffix("_l") for k in names]
            out.append((m.index, keys, np.array([GAIT2392_FORCES[k] for k in keys], dtype=np.float64)))
    return out


def fibre_shares() -> np.ndarray:
    """(muscles,) ``rho``, each muscle's gait2392 fibre share of its musculotendon length along its
    line (module docstring), force-weighted over its counterparts; NaN for the muscles the
    model lacks."""
    out = np.full(NUM_MUSCLES, np.nan)
    for index, keys, forces in _gait2392_counterparts():
        along = np.array([GAIT2392_FIBRES[k][0] * math.cos(GAIT2392_FIBRES[k][2]) for k in keys])
        slack = np.array([GAIT2392_FIBRES[k][1] for k in keys])
        out[index] = float(np.sum(forces * along / (along + slack)) / np.sum(forces))
    return out


def human_fibre_lengths() -> np.ndarray:
    """(muscles,) m, each muscle's gait2392 optimal fibre length (``optimal_fiber_length``, as the
    cited file holds it, unscaled), force-weighted over its counterparts: a person's fibre to hold
    a preset's ``L0`` against (:func:`human_fibre_ratios`); NaN for the muscles the model lacks."""
    out = np.full(NUM_MUSCLES, np.nan)
    for index, keys, forces in _gait2392_counterparts():
        out[index] = float(forces @ np.array([GAIT2392_FIBRES[k][0] for k in keys]) / forces.sum())
    return out


def human_fibre_ratios(spec: FibreSpec = None) -> np.ndarray:
    """(muscles,) each muscle's ``L0`` under ``spec`` over :func:`human_fibre_lengths`: how many
    times a person's fibre it is (NaN where gait2392 has no counterpart). The module docstring's
    figures (the leg's: swept 2.1 to 17, myoleg 0.8 to 3.8) are these."""
    return fibre_optimal_lengths(spec) / human_fibre_lengths()


def fibre_optimal_lengths(spec: FibreSpec = None) -> np.ndarray:
    """(muscles,) m, every muscle's optimal fibre length L0 under ``muscle_fibres`` = ``spec``:
    MuJoCo's, from :func:`mujoco_fibres` (``rho l_stand`` for gait2392's muscles, the swept span
    over MyoLeg's range for MyoLeg's, module docstring; else the swept one)."""
    lengthrange, fibres, _ = mujoco_fibres(spec)
    return (lengthrange[:, 1] - lengthrange[:, 0]) / (fibres[:, 1] - fibres[:, 0])


def mujoco_fibres(spec: FibreSpec = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(``lengthrange`` m ``(muscles, 2)``, ``range`` L0 ``(muscles, 2)``, (``lmin``, ``lmax`` L0,
    ``fpmax`` peak forces) ``(muscles, 3)``): what every muscle actuator of the MJCF gets under
    ``spec`` (module docstring; :func:`~.muscles.muscle_mjcf` takes the three)."""
    preset = check_muscle_fibres(spec)
    lengthrange = length_ranges().copy()
    fibres = np.tile(FIBRE_RANGE, (NUM_MUSCLES, 1))
    curves = np.tile((*FORCE_LENGTH_SUPPORT, DEFAULT_PASSIVE_FORCE), (NUM_MUSCLES, 1))
    if preset == "gait2392":
        rho = fibre_shares()
        has = ~np.isnan(rho)
        L0 = rho * standing_lengths()
        support = np.array(FORCE_LENGTH_SUPPORT)
        cited = standing_lengths()[:, None] + (support[None, :] - STANDING_FIBRE_LENGTH) * L0[:, None]
        lengthrange[has] = cited[has]
        fibres[has] = support
    elif preset == "myoleg":
        ranges = myoleg_operating_ranges()
        has = ~np.isnan(ranges[:, 0])
        fibres[has] = ranges[has, :2]
        curves[has] = ranges[has, 2:]
    return lengthrange, fibres, curves


def mujoco_ranges(spec: FibreSpec = None) -> tuple[np.ndarray, np.ndarray]:
    """(``lengthrange`` m, ``range`` L0), each ``(muscles, 2)``: :func:`mujoco_fibres`'s first two."""
    lengthrange, fibres, _ = mujoco_fibres(spec)
    return lengthrange, fibres


def force_length_supports(spec: FibreSpec = None) -> np.ndarray:
    """(muscles, 2) L0, each muscle's active force-length curve's support (``lmin``, ``lmax``)
    under ``spec``: MuJoCo's default :data:`FORCE_LENGTH_SUPPORT`, or MyoLeg's fitted one."""
    return mujoco_fibres(spec)[2][:, :2]


def fibre_length_ranges(spec: FibreSpec = None) -> np.ndarray:
    """(muscles, 2) L0, each muscle's normalised fibre length at its tendon's shortest and longest
    over its joints' ranges (:func:`~.muscles.length_ranges`) under ``spec``, by MuJoCo's map
    (module docstring): what to hold against :func:`force_length_supports`."""
    lengthrange, fibres = mujoco_ranges(spec)
    L0 = (lengthrange[:, 1] - lengthrange[:, 0]) / (fibres[:, 1] - fibres[:, 0])
    return fibres[:, :1] + (length_ranges() - lengthrange[:, :1]) / L0[:, None]


def fibre_sources(spec: FibreSpec = None) -> list[str]:
    """Where each muscle's fibre length comes from under ``spec`` (muscle order), one line each."""
    preset = check_muscle_fibres(spec)
    out = []
    for m in MUSCLES:
        names = gait2392_counterpart(m.name)
        myoleg = myoleg_counterpart(m.name)
        if preset == "gait2392" and names is not None:
            out.append(f"gait2392 {' + '.join(names)}: fibre share x standing length")
        elif preset == "myoleg" and myoleg is not None:
            out.append(f"MyoLeg {' + '.join(myoleg)}: operating range over the swept range")
        else:
            out.append("swept: the tendon's range over 0.3 L0" + ("" if preset == "swept" else
                                                                  f" (no {preset} counterpart)"))
    return out
