"""How far the muscle body's muscles turn each joint: its range of motion under a fibre preset.

    python -m humanoid_crawl_env.muscle_reach [--fibres swept gait2392 myoleg]
        [--joint-strength 50|human] [--forces gait2392|joint_strength] [--no-crawl]

A joint direction's muscles (every muscle that turns that joint axis that way: its monoarticular
muscle and the biarticular ones that share it) fully excited, every other muscle off, on the
body hung by the pelvis without gravity or contacts (:func:`~.mujoco_twin.build_model`), the
other joints held at 0 by a huge armature: the angle the joint reaches after :data:`REACH_SECONDS`
against its limit. A torque motor at its peak reaches the limit; a muscle may stop short where
its own fibre has shortened off its force-length curve or its antagonists' stretched fibres
pull back (their passive force). This is what ``muscle_fibres`` changes (:mod:`.muscle_fibres`).

The reach depends on the peak forces too (a stronger muscle pulls further against its
antagonists' passive forces): by default it is measured on ``joint_strength=50`` with the
default ``muscle_forces`` (``"gait2392"``), the table in ``docs/mujoco.md``; ``--joint-strength``
and ``--forces`` measure another body (``experiments/four-bodies``'s ``muscles``:
``--joint-strength human --forces joint_strength``). Also here: the passive torques at the
standing pose with the muscles off (:func:`standing_passive_torques`) and each muscle's active and
passive force there (:func:`standing_force_shares`).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .body import MOTOR_NAMES, strengths
from .muscle_fibres import MUSCLE_FIBRE_PRESETS, FibreSpec, mujoco_fibres
from .muscle_strength import DEFAULT_MUSCLE_FORCES, MUSCLE_FORCE_PRESETS, ForceSpec, muscle_peak_forces
from .muscles import MUSCLES, muscle_mjcf

REACH_SECONDS = 2.0
"""s of full excitation: every joint of the hung body has come to rest within a few degrees by then
(measured: between 2 and 3 s the angles move by at most 9 degrees, the shoulder's and, under
``"gait2392"``, the waist's, which sway; every other by under 1)."""
HELD_ARMATURE = 1e6
"""kg m^2 on every joint but the one turned: holds them at 0 (as ``tests/test_muscles.py`` does)."""


def hung_model(fibres: FibreSpec = None, forces: ForceSpec = None, joint_strength: float | str = 50.0) -> Any:
    """The muscle body's MuJoCo model hung by the pelvis without gravity or contacts
    (:func:`~.mujoco_twin.build_model`), under ``muscle_fibres`` = ``fibres``, ``muscle_forces`` =
    ``forces`` and ``joint_strength`` (N·m, or ``"human"``): what :func:`reach` and
    :func:`standing_passive_torques` measure on."""
    from .mujoco_twin import build_model

    human = isinstance(joint_strength, str) and joint_strength == "human"
    peak = muscle_peak_forces(strengths(joint_strength), human, forces)
    return build_model(240, fixed_base=True, gravity=False, contacts=False,
                       body_xml=muscle_mjcf(peak, *mujoco_fibres(fibres)))


def standing_passive_torques(fibres: FibreSpec = None, forces: ForceSpec = None,
                             joint_strength: float | str = 50.0) -> dict[str, float]:
    """motor -> N·m, the torque every muscle's passive force makes about that joint axis at the
    standing pose (every joint at 0), all muscles off (activation 0): MuJoCo's ``qfrc_actuator``
    there, positive the motor's positive way, on :func:`hung_model`. A body that stands limp
    should feel little of it; the left and right legs' agree (a mirror pair's torques equal, or
    opposite on an axis whose sense the mirror flips)."""
    import mujoco

    model = hung_model(fibres, forces, joint_strength)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return {motor: float(data.qfrc_actuator[model.jnt_dofadr[model.joint(motor).id]]) for motor in MOTOR_NAMES}


def standing_force_shares(fibres: FibreSpec = None) -> tuple[np.ndarray, np.ndarray]:
    """((muscles,) active, (muscles,) passive), each muscle's force at the standing pose over its
    peak isometric force under ``muscle_fibres`` = ``fibres``, at rest: the active one with the
    muscle fully active (MuJoCo's force-length curve at the fibre's standing length), the passive
    one with it off. The force a muscle has to give where a crawl starts (independent of the
    peak forces)."""
    import mujoco

    model = hung_model(fibres)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    passive = 0.0 - np.array(data.actuator_force, dtype=np.float64)
    data.act[:] = 1.0
    mujoco.mj_forward(model, data)
    active = -np.array(data.actuator_force, dtype=np.float64) - passive
    peak = model.actuator_gainprm[:, 2]
    return active / peak, passive / peak


def reach(fibres: FibreSpec = None, forces: ForceSpec = None, joint_strength: float | str = 50.0,
          seconds: float = REACH_SECONDS, pose: Mapping[str, float] | None = None,
          ) -> dict[tuple[str, int], tuple[float, float]]:
    """(motor, sign) -> (angle reached, the joint's limit that way), rad, for every left and
    mid-line joint direction (the right mirrors the left), under ``muscle_fibres`` = ``fibres``,
    ``muscle_forces`` = ``forces`` and ``joint_strength`` (module docstring); the other joints
    held at ``pose`` ({motor: rad}, the rest at 0; e.g. the knee at 90 degrees while the hip
    flexes, a crawl's posture)."""
    import mujoco

    model = hung_model(fibres, forces, joint_strength)
    data = mujoco.MjData(model)
    steps = int(round(seconds / model.opt.timestep))
    out: dict[tuple[str, int], tuple[float, float]] = {}
    for motor in MOTOR_NAMES:
        if motor.startswith("right_"):
            continue
        joint = model.joint(motor).id
        lo, hi = model.jnt_range[joint]
        for sign in (1, -1):
            mujoco.mj_resetData(model, data)
            for other, angle in (pose or {}).items():
                if other != motor:
                    data.qpos[model.jnt_qposadr[model.joint(other).id]] = angle
            data.ctrl[:] = [1.0 if (motor, sign) in m.spans else 0.0 for m in MUSCLES]
            model.dof_armature[:] = HELD_ARMATURE
            model.dof_armature[model.jnt_dofadr[joint]] = 0.0
            for _ in range(steps):
                mujoco.mj_step(model, data)
            out[motor, sign] = (float(data.qpos[model.jnt_qposadr[joint]]), float(hi if sign > 0 else lo))
    return out


def crawl_reach(fibres: FibreSpec = None, forces: ForceSpec = None, joint_strength: float | str = 50.0,
                ) -> tuple[float, float]:
    """rad, (left hip flexion reached with the knee held at 90 degrees, left knee flexion reached
    with the hip held at 90 degrees): :func:`reach` in a crawl's posture."""
    right = math.pi / 2
    hip = reach(fibres, forces, joint_strength, pose={"left_knee_flexion": right})["left_hip_flexion", 1][0]
    knee = reach(fibres, forces, joint_strength, pose={"left_hip_flexion": right})["left_knee_flexion", 1][0]
    return hip, knee


def _strength(text: str) -> float | str:
    """A ``--joint-strength`` value: ``"human"`` or N·m, else argparse's one-line refusal."""
    if text == "human":
        return text
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be N·m or 'human'; got {text!r}") from None


def main(argv: Sequence[str] | None = None) -> None:
    """Print each joint direction's reach (degrees) under each preset asked for, beside its limit,
    then the crawl posture's two (:func:`crawl_reach`), for the strength and forces asked for."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fibres", nargs="+", default=list(MUSCLE_FIBRE_PRESETS), choices=MUSCLE_FIBRE_PRESETS)
    parser.add_argument("--joint-strength", type=_strength, default=50.0,
                        help="the env's joint_strength: N·m for every motor, or 'human' (default 50)")
    parser.add_argument("--forces", default=None, choices=MUSCLE_FORCE_PRESETS,
                        help="the env's muscle_forces preset (default: its default, gait2392)")
    parser.add_argument("--no-crawl", action="store_true", help="skip the crawl posture's two reaches")
    args = parser.parse_args(argv)
    tables = {name: reach(name, args.forces, args.joint_strength) for name in args.fibres}
    print(f"joint_strength={args.joint_strength} muscle_forces={args.forces or DEFAULT_MUSCLE_FORCES}")
    print("| joint direction | limit (deg) | " + " | ".join(f"`{n}` (deg)" for n in args.fibres) + " |")
    print("|---|---|" + "---|" * len(args.fibres))
    for (motor, sign), (_, limit) in tables[args.fibres[0]].items():
        reached = " | ".join(f"{np.degrees(tables[n][motor, sign][0]):.0f}" for n in args.fibres)
        print(f"| {motor.removeprefix('left_')} {'+' if sign > 0 else '-'} | {np.degrees(limit):.0f} | {reached} |")
    if not args.no_crawl:
        for name in args.fibres:
            hip, knee = crawl_reach(name, args.forces, args.joint_strength)
            print(f"{name}: in a crawl's posture the hip flexes to {np.degrees(hip):.0f} (knee at 90), "
                  f"the knee to {np.degrees(knee):.0f} (hip at 90)")


if __name__ == "__main__":
    main()
