"""How far the muscle body's muscles turn each joint: its range of motion under a fibre preset.

    python -m humanoid_crawl_env.muscle_reach [--fibres swept gait2392]

A joint direction's muscles (every muscle that turns that joint axis that way: its monoarticular
muscle and the biarticular ones that share it) fully excited, every other muscle off, on the
body hung by the pelvis without gravity or contacts (:func:`~.mujoco_twin.build_model`), the
other joints held at 0 by a huge armature: the angle the joint reaches after :data:`REACH_SECONDS`
against its limit. A torque motor at its peak reaches the limit; a muscle may stop short where
its own fibre has shortened off its force-length curve or its antagonists' stretched fibres
pull back (their passive force). This is what ``muscle_fibres`` changes (:mod:`.muscle_fibres`).
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence

import numpy as np

from .body import MOTOR_NAMES, strengths
from .muscle_fibres import MUSCLE_FIBRE_PRESETS, FibreSpec, mujoco_fibres
from .muscle_strength import ForceSpec, muscle_peak_forces
from .muscles import MUSCLES, muscle_mjcf

REACH_SECONDS = 2.0
"""s of full excitation: every joint of the hung body has come to rest within a few degrees by then
(measured: between 2 and 3 s the angles move by at most 9 degrees, the shoulder's and, under
``"gait2392"``, the waist's, which sway; every other by under 1)."""
HELD_ARMATURE = 1e6
"""kg m^2 on every joint but the one turned: holds them at 0 (as ``tests/test_muscles.py`` does)."""


def reach(fibres: FibreSpec = None, forces: ForceSpec = None, joint_strength: float | str = 50.0,
          seconds: float = REACH_SECONDS, pose: Mapping[str, float] | None = None,
          ) -> dict[tuple[str, int], tuple[float, float]]:
    """(motor, sign) -> (angle reached, the joint's limit that way), rad, for every left and
    mid-line joint direction (the right mirrors the left), under ``muscle_fibres`` = ``fibres``,
    ``muscle_forces`` = ``forces`` and ``joint_strength`` (module docstring); the other joints
    held at ``pose`` ({motor: rad}, the rest at 0; e.g. the knee at 90 degrees while the hip
    flexes, a crawl's posture)."""
    import mujoco

    from .mujoco_twin import build_model

    human = isinstance(joint_strength, str) and joint_strength == "human"
    peak = muscle_peak_forces(strengths(joint_strength), human, forces)
    model = build_model(240, fixed_base=True, gravity=False, contacts=False,
                        body_xml=muscle_mjcf(peak, *mujoco_fibres(fibres)))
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


def main(argv: Sequence[str] | None = None) -> None:
    """Print each joint direction's reach (degrees) under each preset asked for, beside its limit."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fibres", nargs="+", default=list(MUSCLE_FIBRE_PRESETS), choices=MUSCLE_FIBRE_PRESETS)
    args = parser.parse_args(argv)
    tables = {name: reach(name) for name in args.fibres}
    print("| joint direction | limit (deg) | " + " | ".join(f"`{n}` (deg)" for n in args.fibres) + " |")
    print("|---|---|" + "---|" * len(args.fibres))
    for (motor, sign), (_, limit) in tables[args.fibres[0]].items():
        reached = " | ".join(f"{np.degrees(tables[n][motor, sign][0]):.0f}" for n in args.fibres)
        print(f"| {motor.removeprefix('left_')} {'+' if sign > 0 else '-'} | {np.degrees(limit):.0f} | {reached} |")


if __name__ == "__main__":
    main()
