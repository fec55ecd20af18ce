"""MyoSuite's MyoLeg: the operating ranges of its MuJoCo muscles, for ``muscle_fibres="myoleg"``.

MyoLeg (V. Caggiano, H. Wang, G. Durandau, M. Sartori and V. Kumar, "MyoSuite: a contact-rich
simulation suite for musculoskeletal motor control", *Proc. L4DC* 2022; the models of MyoSim,
repository ``MyoHub/myo_sim``) is the lower limb of Rajagopal et al.'s OpenSim model (A. Rajagopal
et al., "Full-body musculoskeletal model for muscle-driven simulation of human gait", *IEEE Trans.
Biomed. Eng.* 63 (2016) 2068-2079) converted to MuJoCo's ``muscle`` by MyoConverter (H. Wang et
al., "MyoSim: fast and physiologically realistic MuJoCo models for musculoskeletal and
exoskeletal studies", *Proc. ICRA* 2022), whose step 3 fits each muscle's MuJoCo parameters so
that its force over the model's joint ranges matches OpenSim's: the operating range ``range``
(the normalised fibre length at the ends of the muscle's length range over the joints' ranges),
the force-length curve's ``lmin`` and ``lmax`` and the passive force ``fpmax``. Those are the
values of :data:`MYOLEG_RIGHT` and :data:`MYOLEG_LEFT`, copied as the file holds them
(``gainprm``, equal to its ``biasprm``): repository ``MyoHub/myo_sim``, file
``leg/assets/myolegs_muscle.xml``, commit ``2cef885481677742e4d19adb934b1b7be438cf6a``
(:data:`MYOLEG_SOURCE`).

**The two sides' fits differ, and the mean is taken.** The two legs' ``range`` (set by the
model's muscle paths over its joint ranges) agree to every digit in the file, but each side's
fitted ``lmin``, ``lmax``, ``fpmax`` and ``force`` came out apart: ``bfsh`` has ``lmax`` 1.597 and
``fpmax`` 1.58 on the right, 3.145 and 0.92 on the left; ``glmax3``'s ``lmin`` is 0.82 right,
0.32 left; ``addmagMid``'s ``fpmax`` 1.69 right, 0.87 left (of the 29 muscles taken here, the
``fpmax`` of 13 differ by more than a fifth of the smaller). With the paths equal, the
differences are the fits', not the anatomy's, and the passive curve is their least determined
part: standing (knee straight), the right ``bfsh`` pulls passively at 0.35 of its peak, the left
at 0.02. Taking one side gives our body one fit's scatter (the right side's, taken first, put a
passive 25 N·m knee-flexing torque on the body standing limp); :data:`MYOLEG_MUSCLES`, what
:func:`myoleg_operating_ranges` uses, is the two sides' mean, entry by entry, the estimate that
prefers neither fit (``tests/test_muscle_fibres.py`` bounds the passive torques it gives: at most
5.3 % of a joint's strength standing, measured).

What they give our body (:mod:`.muscle_fibres`): a fibre that goes over our joints' ranges
through the same normalised lengths as the fitted human muscle goes through over its own, on the
same curves, whatever our tendons' lengths and moment arms. Its ``L0`` is our tendon's swept span
over the cited range's width, which keeps a human's fibre excursion per joint range.
"""

from __future__ import annotations

import numpy as np

from .muscles import MUSCLES, NUM_MUSCLES

MYOLEG_SOURCE = ("MyoSuite's MyoLeg (Rajagopal et al. 2016 via MyoConverter), MyoHub/myo_sim "
                 "leg/assets/myolegs_muscle.xml @ 2cef88548167")

MYOLEG_RIGHT: dict[str, tuple[float, float, float, float, float, float]] = {
    "iliacus": (0.24456, 1.23695, 977.408, 0.0058227, 1.83512, 1.82107),
    "psoas": (0.497633, 1.12953, 1385.41, 0.0134813, 1.52019, 1.47869),
    "glmax1": (0.680894, 1.34594, 1293.79, 0.0, 1.99579, 1.86621),
    "glmax2": (0.684001, 1.42041, 1308.46, 0.0, 3.44601, 1.22459),
    "glmax3": (1.36664, 1.8, 928.184, 0.824721, 3.5, 1.37074),
    "glmed1": (0.103084, 1.4555, 1018.46, 0.0, 3.49286, 1.55125),
    "glmed2": (0.147694, 1.46079, 715.019, 0.0, 3.5, 1.62169),
    "glmed3": (0.125877, 1.51901, 828.084, 0.0, 3.5, 1.38543),
    "glmin1": (0.1, 1.44635, 357.161, 0.0576443, 3.07057, 1.2057),
    "glmin2": (0.1, 1.60052, 392.017, 0.05, 3.5, 1.20071),
    "glmin3": (0.1, 1.8, 386.063, 0.0906571, 3.5, 1.40703),
    "addbrev": (0.381903, 1.46199, 604.625, 0.0669801, 2.99607, 1.34206),
    "addlong": (0.361607, 1.56839, 881.938, 0.126715, 3.5, 1.50984),
    "addmagDist": (0.647072, 1.32551, 576.186, 0.000543367, 2.1578, 1.60782),
    "addmagIsch": (0.662907, 1.54717, 564.689, 0.132471, 3.5, 1.6643),
    "addmagMid": (0.477896, 1.27927, 577.178, 0.0269359, 2.05759, 1.69396),
    "addmagProx": (0.1628, 1.1024, 575.376, 0.0, 1.50093, 1.38182),
    "recfem": (0.1, 1.8, 2211.57, 0.1, 3.5, 1.78166),
    "vasint": (0.804197, 1.8, 1759.46, 0.408078, 3.5, 0.993224),
    "vaslat": (0.754438, 1.8, 5318.07, 0.3408, 3.5, 2.0),
    "vasmed": (1.14989, 1.61299, 2423.69, 0.682608, 3.5, 1.40617),
    "semimem": (0.1, 1.8, 2249.55, 0.0886069, 3.5, 1.07055),
    "semiten": (0.389685, 1.68623, 583.121, 0.0, 3.5, 1.57478),
    "bflh": (0.1, 1.8, 1328.94, 0.05, 3.5, 1.98303),
    "bfsh": (0.406318, 1.19782, 586.382, 0.0, 1.59685, 1.58092),
    "gaslat": (0.1, 1.49069, 1318.66, 0.05, 3.5, 1.90363),
    "gasmed": (0.1, 1.45, 2237.29, 0.0989568, 3.5, 1.51773),
    "soleus": (0.360484, 1.51929, 5322.19, 0.142043, 3.39743, 1.5467),
    "tibant": (0.601012, 1.38869, 1152.86, 0.241731, 2.70077, 1.34727),
}
"""Per MyoLeg muscle (its name without ``_r``): the right leg's ``gainprm`` ``range[0]``,
``range[1]`` (L0), ``force`` (N, its fitted peak), ``lmin``, ``lmax`` (L0) and ``fpmax`` (peak
forces), as :data:`MYOLEG_SOURCE` holds them (``gainprm`` equals ``biasprm`` there)."""

MYOLEG_LEFT: dict[str, tuple[float, float, float, float, float, float]] = {
    "iliacus": (0.24456, 1.23695, 974.831, 0.0, 1.8511, 1.69465),
    "psoas": (0.497633, 1.12953, 1366.97, 0.0118191, 1.73378, 1.03401),
    "glmax1": (0.680894, 1.34594, 1272.23, 0.0, 2.05861, 1.422),
    "glmax2": (0.684001, 1.42041, 1308.55, 0.000794702, 3.38516, 0.806346),
    "glmax3": (1.36664, 1.8, 929.762, 0.322928, 3.5, 1.93452),
    "glmed1": (0.103084, 1.4555, 1018.93, 4.15271e-06, 3.48299, 1.46926),
    "glmed2": (0.147694, 1.46079, 716.963, 0.0, 3.39296, 1.74572),
    "glmed3": (0.125877, 1.51901, 826.643, 0.000637198, 3.49115, 1.65163),
    "glmin1": (0.1, 1.44635, 357.562, 0.0602573, 3.02127, 1.3101),
    "glmin2": (0.1, 1.60052, 391.417, 0.1, 3.5, 1.19315),
    "glmin3": (0.1, 1.8, 389.612, 0.0939983, 3.5, 1.15519),
    "addbrev": (0.381903, 1.46199, 602.897, 0.0683724, 3.07879, 1.3614),
    "addlong": (0.361607, 1.56839, 881.343, 0.125586, 3.49915, 1.54262),
    "addmagDist": (0.647072, 1.32551, 581.265, 0.0381507, 2.10964, 1.23765),
    "addmagIsch": (0.662907, 1.54717, 566.285, 0.139716, 3.49861, 1.14344),
    "addmagMid": (0.477896, 1.27927, 578.677, 0.0208952, 2.02504, 0.870476),
    "addmagProx": (0.1628, 1.1024, 568.695, 0.0, 2.16935, 1.06805),
    "recfem": (0.1, 1.8, 2205.94, 0.1, 3.5, 1.95607),
    "vasint": (0.804197, 1.8, 1759.59, 0.403463, 3.5, 1.60134),
    "vaslat": (0.754438, 1.8, 5322.59, 0.340667, 3.5, 1.80773),
    "vasmed": (1.14989, 1.61299, 2422.17, 0.412194, 3.49301, 1.4918),
    "semimem": (0.1, 1.8, 2196.22, 0.05, 3.49955, 1.30483),
    "semiten": (0.389685, 1.68623, 579.776, 0.0312812, 3.5, 1.94751),
    "bflh": (0.1, 1.8, 1327.75, 0.05, 3.5, 1.75486),
    "bfsh": (0.406318, 1.19782, 556.777, 0.0, 3.14497, 0.922935),
    "gaslat": (0.1, 1.49069, 1324.37, 0.05, 3.5, 1.93411),
    "gasmed": (0.1, 1.45, 2245.47, 0.0869909, 3.46941, 1.38125),
    "soleus": (0.360484, 1.51929, 5284.56, 0.130611, 3.5, 1.35441),
    "tibant": (0.601012, 1.38869, 1143.45, 0.235755, 3.05219, 1.36022),
}
"""The same for the left leg's muscles (``_l``): its ``range`` is the right's, its fitted
``force``, ``lmin``, ``lmax`` and ``fpmax`` are not (module docstring)."""

MYOLEG_MUSCLES: dict[str, tuple[float, float, float, float, float, float]] = {
    name: tuple(float(0.5 * (r + l)) for r, l in zip(MYOLEG_RIGHT[name], MYOLEG_LEFT[name])) for name in MYOLEG_RIGHT}
"""Per MyoLeg muscle, what ``muscle_fibres="myoleg"`` takes: the mean of its two sides' fits
(:data:`MYOLEG_RIGHT`, :data:`MYOLEG_LEFT`), entry by entry, in their order (module docstring)."""

MYOLEG_COUNTERPARTS: dict[str, tuple[str, ...]] = {
    "iliopsoas": ("iliacus", "psoas"),
    "gluteus_maximus": ("glmax1", "glmax2", "glmax3"),
    "gluteus_medius": ("glmed1", "glmed2", "glmed3", "glmin1", "glmin2", "glmin3"),
    "adductors": ("addbrev", "addlong", "addmagDist", "addmagIsch", "addmagMid", "addmagProx"),
    "rectus_femoris": ("recfem",),
    "vasti": ("vasint", "vaslat", "vasmed"),
    "hamstrings": ("semimem", "semiten", "bflh"),
    "biceps_femoris_short": ("bfsh",),
    "gastrocnemius": ("gaslat", "gasmed"),
    "soleus": ("soleus",),
    "tibialis_anterior": ("tibant",),
}
"""Our leg muscle (sideless) -> the MyoLeg muscles it stands for: gait2392's counterparts
(:data:`~.muscle_strength.GAIT2392_COUNTERPARTS`) under Rajagopal's names (the adductor magnus in
four parts there, three in gait2392; Rajagopal's model has no pectineus). MyoLeg has no trunk,
arms or neck: those muscles keep ``"swept"``'s lengths."""


def myoleg_counterpart(muscle: str) -> tuple[str, ...] | None:
    """The MyoLeg muscles one of ours (full name) stands for, or None."""
    sideless = muscle.split("_", 1)[1] if muscle.startswith(("left_", "right_")) else muscle
    return MYOLEG_COUNTERPARTS.get(sideless)


def myoleg_operating_ranges() -> np.ndarray:
    """(muscles, 5.0): each leg muscle's ``range[0]``, ``range[1]``, ``lmin``, ``lmax`` and
    ``fpmax``, its MyoLeg counterparts' weighted by their fitted peak forces (the parts that pull
    hardest shape the sum's curve most); NaN rows for the muscles MyoLeg lacks."""
    out = np.full((NUM_MUSCLES, 5), np.nan)
    for m in MUSCLES:
        names = myoleg_counterpart(m.name)
        if names is None:
            continue
        rows = np.array([MYOLEG_MUSCLES[k] for k in names], dtype=np.float64)
        weights = rows[:, 2] / rows[:, 2].sum()
        out[m.index] = weights @ rows[:, [0, 1, 3, 4, 5]]
    return out
