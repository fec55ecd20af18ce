"""What the body changes (issue 49, item 4): each best gait of the four bodies, measured.

    python experiments/four-bodies/analyse.py experiments/four-bodies

For every ``BODY/ga-integral-seedN/best.json`` under the folder, one replay (reset seed 0, the
run's own problem, with the injury tally and contact sensors switched on: they measure and
change nothing of the physics or of an open-loop gait) gives:

- distance (m), energy (the fitness's: N·m·s for torque bodies, metabolic J for muscles), the
  mechanical energy (N·m·s, the paper's measure; for torque bodies the same number), efficiency;
- the injury tally (head N·s, back J, priced total);
- the peak joint torques against the human limits: for every motor its largest |torque| (the
  motors' action x strength, or the torque the muscles make at the joint, ``qfrc_actuator``)
  over its human peak (``human_strength.HUMAN_PEAK_TORQUES``, the direction it turned), the
  largest such ratio and the motors above 1;
- the human-likeness criterion stated in README.md before any run (C1 alternating hips, C2 no
  rolling on the back, C3 a stride), each measure and the verdict.

Writes ``bodies.json`` and ``bodies.md`` into the folder. A diverged replay is reported as such.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from humanoid_crawl_env import MOTOR_NAMES
from humanoid_crawl_env.body_env import CONTACT_GROUPS, OBS_SIZE
from humanoid_crawl_env.human_strength import HUMAN_PEAK_TORQUES
from optimizers.common import OpenLoopController, load_controller
from optimizers.common.storage.results import write_text

BODIES = ("paper", "human", "human-springs", "muscles")
"""The four bodies, in the README's order (each a folder of runs)."""
ANTIPHASE_DEGREES = 135.0
"""C1: the left and right hips' phase difference at their common frequency is at least this."""
BACK_FRACTION = 0.10
"""C2: the back (pelvis or chest) touches the ground at most this fraction of the trial after start_time."""
STRIDE_DEGREES = 10.0
"""C3: each hip's flexion amplitude (sqrt(2) x its standard deviation) is at least this."""
MORE_HUMAN_LIKE = 2
"""README.md, *Reading it*: a body makes gaits more human-like than ``paper`` when at least this
many of its bests (of 3) are human-like and more than ``paper``'s are."""

LEFT_HIP, RIGHT_HIP = MOTOR_NAMES.index("left_hip_flexion"), MOTOR_NAMES.index("right_hip_flexion")
BACK = OBS_SIZE + list(CONTACT_GROUPS).index("back")


def hip_phase_degrees(left: np.ndarray, right: np.ndarray, dt: float) -> tuple[float, float]:
    """(|phase difference| in degrees at the strongest common frequency of the two hip angle
    series, that frequency in Hz), from their cross-spectrum, means removed."""
    a, b = left - left.mean(), right - right.mean()
    fa, fb = np.fft.rfft(a), np.fft.rfft(b)
    cross = fa * np.conj(fb)
    k = int(np.argmax(np.abs(cross[1:]))) + 1  # skip the constant
    return abs(math.degrees(float(np.angle(cross[k])))), float(np.fft.rfftfreq(len(a), dt)[k])


def measure(best: Path) -> dict:
    controller, problem = load_controller(best)
    env = problem.with_env_kwargs(injury=True, contact_sensors=True).make_env()
    base = env.unwrapped
    obs, info = env.reset(seed=0)
    steps, dt = problem.episode_steps, 1.0 / problem.control_hz
    times = np.arange(steps) / problem.control_hz  # as replay and the harness: i * dt differs in the last bit
    planned = controller.actions(times) if isinstance(controller, OpenLoopController) else None
    limits = np.array([[HUMAN_PEAK_TORQUES[n].positive, HUMAN_PEAK_TORQUES[n].negative] for n in MOTOR_NAMES])
    angles, back, peak = [], [], np.zeros((20, 2))  # peak |torque| turning each motor positive, negative
    above, played = np.zeros(20, dtype=int), 0  # control steps in which each motor exceeds a person's peak
    for i in range(steps):
        action = planned[i] if planned is not None else controller.act(obs, float(times[i]))
        obs, _, terminated, _, info = env.step(action)
        if base.actuation == "muscle":  # every physics step's joint torques (the env's own rows), not the last one's
            rows = np.array(base._muscle_rows[2], dtype=np.float64)
        else:  # a torque motor holds its torque over the control step
            rows = (np.minimum(np.maximum(np.asarray(action, dtype=np.float64), -1.0), 1.0) * base.strength)[None, :]
        step_peak = np.stack([np.maximum(rows, 0.0).max(axis=0), np.maximum(-rows, 0.0).max(axis=0)], axis=1)
        peak = np.maximum(peak, step_peak)
        above += (step_peak > limits).any(axis=1)
        played += 1
        if (i + 1) * dt >= base.start_time:
            angles.append(obs[:20].copy())
            back.append(obs[BACK])
        if terminated:
            break
    env.close()
    out = {"run": str(best.parent), "time": info["time"], "diverged": info.get("divergence_reason"),
           "distance": info["distance"], "energy": info["energy"],
           "mechanical_energy": info.get("mechanical_energy", info["energy"]), "efficiency": info["efficiency"],
           "injury_head": info["injury_head"], "injury_back": info["injury_back"], "injury": info["injury"]}
    ratio = peak / limits
    out["peak_torque_over_human"] = float(ratio.max())
    out["motors_above_human"] = [MOTOR_NAMES[i] for i in np.flatnonzero(ratio.max(axis=1) > 1.0)]
    # how often: the share of control steps in which any motor (and each, by name) asks for more than a person has
    out["steps_above_human"] = float(above.max() / played) if played else 0.0
    out["steps_above_human_by_motor"] = {MOTOR_NAMES[i]: float(above[i] / played) for i in np.flatnonzero(above)}
    q = np.array(angles)
    if len(q) >= 2 * problem.control_hz:  # at least 2 s to find a phase in
        phase, frequency = hip_phase_degrees(q[:, LEFT_HIP], q[:, RIGHT_HIP], dt)
        strides = [math.degrees(math.sqrt(2.0) * float(q[:, j].std())) for j in (LEFT_HIP, RIGHT_HIP)]
        back_fraction = float(np.mean(np.array(back) > 0.5))
        out |= {"hip_phase_degrees": phase, "hip_frequency_hz": frequency, "hip_stride_degrees": min(strides),
                "back_fraction": back_fraction,
                "C1": phase >= ANTIPHASE_DEGREES, "C2": back_fraction <= BACK_FRACTION,
                "C3": min(strides) >= STRIDE_DEGREES}
        out["human_like"] = bool(out["C1"] and out["C2"] and out["C3"] and not out["diverged"])
    else:
        out["human_like"] = False
    return out


def main(folder: str) -> None:
    root = Path(folder)
    rows = {body: [measure(b) for b in sorted((root / body).glob("*/best.json"))] for body in BODIES}
    lines = ["| body | run | distance m | energy | mechanical N·m·s | efficiency | injury | peak / human | "
             "steps above human | hip phase ° | hip Hz | stride ° | back | human-like |", "|" + "---|" * 14]
    for body, runs in rows.items():
        for r in runs:
            lines.append(f"| {body} | {Path(r['run']).name} | {r['distance']:.2f} | {r['energy']:.4g} | "
                         f"{r['mechanical_energy']:.4g} | {r['efficiency']:.3g} | {r['injury']:.3g} | "
                         f"{r['peak_torque_over_human']:.2f} | {r['steps_above_human']:.2f} | "
                         f"{r.get('hip_phase_degrees', float('nan')):.0f} | {r.get('hip_frequency_hz', float('nan')):.3g} | "
                         f"{r.get('hip_stride_degrees', float('nan')):.0f} | {r.get('back_fraction', float('nan')):.2f} | "
                         f"{'yes' if r['human_like'] else 'no'}{' (diverged)' if r['diverged'] else ''} |")
    counts = {body: sum(r["human_like"] for r in runs) for body, runs in rows.items()}
    lines += ["", "human-like bests per body: " + ", ".join(f"{b} {n} of {len(rows[b])}" for b, n in counts.items()),
              "", *reading(counts, {body: len(runs) for body, runs in rows.items()}), "",
              "Energy: N·m·s on the torque bodies, metabolic J on `muscles` (its mechanical work beside it). "
              "Peak / human: the largest over the motors of a best's peak torque over the human peak of that "
              "joint direction; steps above human: the largest share of control steps in which one motor "
              "exceeds it (the muscles' torques at every physics step). Hip Hz: the common frequency C1's "
              "phase is taken at."]
    write_text(root / "bodies.json", json.dumps(rows, indent=1) + "\n")
    write_text(root / "bodies.md", "\n".join(lines) + "\n")
    print("\n".join(lines))


def reading(counts: dict[str, int], runs: dict[str, int]) -> list[str]:
    """README.md's *Reading it*, one line a body against ``paper``: whether it makes gaits more
    human-like (:data:`MORE_HUMAN_LIKE` of its bests and more than ``paper``'s). A description of
    these runs, not a test: three seeds give none."""
    out = []
    for body in BODIES[1:]:
        if runs.get(body, 0) == 0:
            out.append(f"- `{body}`: no measured best yet")
            continue
        more = counts[body] >= MORE_HUMAN_LIKE and counts[body] > counts.get("paper", 0)
        out.append(f"- `{body}` {'makes' if more else 'does not make'} gaits more human-like than `paper` "
                   f"({counts[body]} of {runs[body]} human-like, against {counts.get('paper', 0)} of "
                   f"{runs.get('paper', 0)}; the rule: at least {MORE_HUMAN_LIKE} and more than `paper`'s)")
    return out



if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else str(Path(__file__).parent))
