"""HumanoidCrawl-v0's body env: the humanoid of Rosen (2008), engine-neutral.

:class:`HumanoidCrawlBodyEnv` is everything of the env that no physics engine decides: the
spaces, the keywords and their checks, the reward and its tally, ``info``, the divergence
contract (:mod:`.divergence`), the episode's draws (friction, start noise, pushes) and the
:meth:`~HumanoidCrawlBodyEnv.play` and :meth:`~HumanoidCrawlBodyEnv.play_policy` loops. Each
engine's env derives from it, as Gymnasium's MuJoCo envs derive from ``MujocoEnv``, and fills
in the engine hooks below: :class:`~.env.HumanoidCrawlEnv` (PyBullet, the default) and
:class:`~.mujoco_env.HumanoidCrawlMujocoEnv` (MuJoCo, the twin). Neither derives from the other.

Engine hooks (:data:`ENGINE_HOOKS`; each raises ``NotImplementedError`` here):

| hook | what the engine does |
|---|---|
| ``_check_engine()`` | refuse, before connecting, a keyword value the engine does not have |
| ``_connect()`` / ``_disconnect()`` | open this env's own engine (at construction, and at a reset after ``close()``) / close it |
| ``_build_world(friction)`` | a fresh world for an episode: the ground (a rough patch drawn from ``np_random``), the standing body on it with ``friction``, and :meth:`~HumanoidCrawlBodyEnv._draw_start_noise`'s start noise applied; returns the :class:`~.terrain.Ground` |
| ``_injury_tally()`` | a new :class:`InjuryMeter` of this world (``injury=True``) |
| ``_simulate(torques)`` | one control step: ``frame_skip`` physics steps holding ``torques`` (N·m, motor order), the due push (:class:`Pushes`) and the injury tally applied per physics step; adds ``frame_skip`` to ``_substeps`` |
| ``_read_body(forward_kinematics)`` | the joint angles and velocities, pelvis quaternion (x, y, z, w), linear and angular velocity (world axes) as one list, and the whole-body centre of mass (m) |
| ``_whole_body_com()`` | the whole-body centre of mass alone (m) |
| ``_pelvis_motion()`` | the pelvis's position (m) and linear velocity (m/s), for the divergence check |
| ``_pelvis_quaternion()`` | the pelvis's orientation (x, y, z, w), for its heading (:mod:`.directed`) |
| ``_engine_warning()`` | the engine's own word that its state is unstable, or None |
| ``_contacts()`` | 1.0 or 0.0 per :data:`CONTACT_GROUPS` touching the ground |
| ``rgb_frame()`` | an ``rgb_array`` frame following the centre of mass |
| ``_draw_window()`` | a ``human`` frame (only an engine that accepts ``render_mode="human"``) |
| ``_muscle_step_energy()`` | the metabolic energy (J) of the last ``_simulate`` (only an engine that accepts ``actuation="muscle"``) |
| ``_muscle_state()`` | every muscle's length (m), lengthening velocity (m/s), activation, muscle order (likewise) |

With ``joint_springs`` on, ``_simulate`` also adds the passive joint torques
(:meth:`~.joint_springs.JointSprings.torques` of the state before each physics step) to the
motors' (or muscles').
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import EzPickle

from .body import DEFAULT_STRENGTH, MOTOR_NAMES, NUM_MOTORS, StrengthSpec, strengths
from .directed import (DEFAULT_HEADING_WINDOW, DEFAULT_TURN_TRANSLATION_WEIGHT, HeadingTally, body_displacement,
                       directed_fitnesses, pelvis_heading)
from .divergence import divergence_reason
from .joint_springs import JointSprings, SpringSpec, joint_springs as make_springs
from .muscle_fibres import FibreSpec, check_muscle_fibres
from .muscle_strength import ForceSpec, muscle_peak_forces
from .muscles import MUSCLE_NAMES, NUM_MUSCLES
from .tally import DEFAULT_EFFICIENCY_K, DEFAULT_START_TIME, EpisodeTally, safe_efficiency, step_energy
from .terrain import (DEFAULT_ROUGH_AMPLITUDE, DEFAULT_ROUGH_WAVELENGTH, DEFAULT_SLOPE_DEGREES, TERRAINS,
                      Ground)

OBS_SIZE = 2 * NUM_MOTORS + 4 + 3 + 3 + 1 + 2
"""Entries of the observation (without ``contact_sensors``)."""
CONTACT_GROUPS: dict[str, tuple[str, ...]] = {
    "head": ("head",), "left_hand": ("left_hand",), "right_hand": ("right_hand",),
    "left_foot": ("left_foot",), "right_foot": ("right_foot",), "back": ("pelvis", "chest"),
}
"""With ``contact_sensors``, the observation's last entries, in this order: 1.0 where one of
the group's segments touches the ground after the step (a contact point at zero or negative
separation: PyBullet also reports points a few millimetres apart, MuJoCo does not), else 0.0 (the back is the trunk,
pelvis or chest, as in the injury tally)."""
DEFAULT_ENERGY_WEIGHT = 1e-4
"""m per N·m·s: the reward's price of energy. A moderate gait spends ~10^4 N·m·s in 20 s,
so this charges it ~1 m, the same order as the distance it covers: neither term swamps
the other. The paper has no reward, only the fitness; this weight is ours."""
ACTUATIONS = ("torque", "muscle")
"""How the body is driven: ``"torque"``, the paper's motors (one torque per joint axis, §2.1), or
``"muscle"``, MuJoCo's muscles on tendons between attachment sites (§4; :mod:`.muscles`)."""
DEFAULT_METABOLIC_K = 1000.0
"""J, the k of distance / (energy + k) meant for ``actuation="muscle"`` (equal to
:data:`~.tally.DEFAULT_EFFICIENCY_K`, the default ``efficiency_k`` of every body, so the muscle
body's default is this value), where ``energy`` is metabolic (J, Minetti & Alexander 1997, :mod:`.muscles`). The same
rule as :data:`~.tally.DEFAULT_EFFICIENCY_K`'s: large enough that lying still (the settling body's
few centimetres, for the metabolic cost of keeping activations near zero) scores below any
gait, small enough that it does not swamp a gait's energy. A 70 kg person walking spends about
200 W of metabolic power above rest (so ~4,000 J in a 20 s trial), so 1000 J is a quarter of a
walk's trial, as 1000 N·m·s is a fraction of a torque gait's ~13,000 N·m·s (ours, stated)."""
ENGINES = ("pybullet", "mujoco")
"""Physics engines: PyBullet (the default, the paper's problem) or MuJoCo (the twin, :mod:`.mujoco_env`)."""
ENGINE_LACKS: dict[str, dict[str, tuple[Any, ...]]] = {"pybullet": {},
                                                      "mujoco": {}}
"""Per engine, the values of the varied worlds' env keywords it does not have yet (refused by name)."""
RENDER_MODES = ("human", "rgb_array")
"""Every ``render_mode`` this body's envs know; an engine's class lists in ``metadata`` only those
it has (Gymnasium's convention: ``check_env`` makes one env per listed mode)."""
DEFAULT_FRICTION = 0.8
"""Coefficient of friction of every body-plane contact (rubber on concrete is ~0.6 to 0.9).
The paper says only "a flat plane with friction" (§2.1)."""
DEFAULT_PUSH_INTERVAL = 4.0
"""s, the mean time between pushes (each gap drawn from 0.5 to 1.5 times it): four or five
pushes in a 20 s trial, the first after ``start_time``, so that every gait meets several
and none can be tuned to one moment."""
MIN_PUSH_INTERVAL = 0.5
"""s, the shortest accepted mean time between pushes: gaps of at least 0.25 s, at most about 40
pushes in a 20 s trial, so each is a shove the body answers (the largest, 3 m/s, is stopped by
friction 0.8 in about 0.4 s), not a steady wind. Measured (``experiments/push-bounds/``, five
seeds, 20 s): 200 N·s every 0.5 s moves the limp body 2.1 m (median; at most 4.4 m) against 0.01 m
without pushes, and the committed best ga-integral-seed0 4.1 m (at most 8.3 m) against its
10.4 m, so no push lets a gait score more than it walks; every 0.05 s (the earlier bound) the
same pushes carried the limp body 26 m (at most 49 m) and the gait 28 m (at most 60 m)."""
MAX_PUSH_INTERVAL = 1e6
"""s, the longest accepted mean time between pushes (any gap beyond the episode means no push after the first)."""
MIN_PHYSICS_HZ = 240
"""Hz, the slowest accepted physics rate, from a measured table (``experiments/physics-rates/``:
three committed bests and the limp body at 30 to 960 Hz, five nudged trials each, both
engines). Below 240 Hz the integrator, not the gait, makes the result: PyBullet at 30 and 60 Hz
flings the actuated body (pelvis at 150 to 170 m/s, centre of mass up to 79 m high, medians of
21 to 72 m against 9 to 11 m at 240 Hz), at 120 Hz the medians fall to a third or a tenth;
MuJoCo blows up at 30 and 60 Hz and, in one trial of five, at 120 Hz (a distance of 5e67 m).
From 240 Hz up the fastest pelvis (3 to 4 m/s) and the highest centre of mass (1.0 m) no longer
change with the rate, and the medians stay within the gaits' own chaos (PyBullet's
ga-integral-seed0 8.85, 7.32, 8.10 m at 240, 480, 960 Hz; a gait evolved at 240 Hz may lose up
to half at 480). 240 Hz is the default, at which every recorded result was made."""
MAX_PHYSICS_HZ = 2400
"""Hz, the fastest accepted physics rate: ten times the default. The cost grows with the rate
(one 20 s trial with ``env.step``: 0.73 s at 240 Hz, 2.47 s at 960 Hz in PyBullet; 0.40 and
1.24 s in MuJoCo, ``experiments/physics-rates/``), and from 240 Hz up the table shows no more
stability to buy; a faster rate would spend an optimiser's time for nothing."""
MIN_CONTROL_HZ = 10
"""Hz, the slowest accepted control rate (a control step of at most 0.1 s): a gait's
oscillators run at about 1 to 3 Hz (the paper's frequencies, §2.2), and 10 actions a second
still draws a 3 Hz sine with three points a cycle; ``control_hz`` must also divide ``physics_hz``."""
MIN_RENDER_SIDE, MAX_RENDER_SIDE = 16, 4096
"""Pixels, the accepted ``render_width`` and ``render_height``: a frame under 16 pixels shows no
body; 4096 is the widest screen a frame is meant for (and the renderers allocate per pixel)."""
MAX_RENDER_PIXELS = 2048 * 2048
"""The largest accepted ``render_width x render_height``: PyBullet's ER_TINY_RENDERER holds
about 38 bytes a pixel while it draws (measured: 2048 x 2048 took the process from 75 to 228
MB), so this keeps a frame to about 160 MB; 16000 x 16000 (256 Mpixel) made it abort after 3
GB, and a negative size killed it with std::bad_alloc, both before any Python error."""
MAX_FRICTION = 10.0
"""The largest accepted coefficient of friction (``friction`` and ``friction_range``): rubber on
concrete is about 0.6 to 0.9 and 10 already holds like glue; a larger number is a typo."""
MAX_PUSH = 200.0
"""N·s, the largest accepted push: it gives the 70 kg body about 3 m/s (the pelvis, struck,
up to 9 m/s for a moment: ``experiments/push-bounds/``), a shove that would fell a standing
person; a larger number is a typo. The robust problem's pushes are 20 N·s every 4 s."""


MAX_START_NOISE_RAD = math.pi
"""Largest start noise on a joint angle: half a turn either way already reaches every angle."""
MAX_START_NOISE_RAD_S = 100.0
"""Largest start noise on a joint velocity, rad/s: far beyond what the motors reach (a few tens)."""


def _is_number(x: Any) -> bool:
    return not isinstance(x, (bool, np.bool_)) and isinstance(x, (int, float, np.integer, np.floating))


def _is_integer(x: Any) -> bool:
    return not isinstance(x, (bool, np.bool_)) and isinstance(x, (int, np.integer))


def _check_rates(physics_hz: Any, control_hz: Any) -> None:
    """Refuse, in one line naming the keyword, a physics or control rate outside its range."""
    if not (_is_integer(physics_hz) and MIN_PHYSICS_HZ <= physics_hz <= MAX_PHYSICS_HZ):
        raise ValueError(f"physics_hz must be an integer in [{MIN_PHYSICS_HZ}, {MAX_PHYSICS_HZ}] (physics steps "
                         f"per second; below {MIN_PHYSICS_HZ} the results depend on the integrator); "
                         f"got {physics_hz!r}")
    if not (_is_integer(control_hz) and MIN_CONTROL_HZ <= control_hz <= physics_hz and physics_hz % control_hz == 0):
        divisors = [d for d in range(MIN_CONTROL_HZ, int(physics_hz) + 1) if physics_hz % d == 0]
        raise ValueError(f"control_hz must divide physics_hz ({physics_hz}) and be in "
                         f"[{MIN_CONTROL_HZ}, {physics_hz}]: one of {', '.join(map(str, divisors))} (Hz); got {control_hz!r}")


def _check_render_size(width: Any, height: Any) -> None:
    """Refuse, before any renderer sees them, frame sizes outside their range (PyBullet aborts the
    process on a negative or huge one, with no Python error)."""
    for name, value in (("render_width", width), ("render_height", height)):
        if not (_is_integer(value) and MIN_RENDER_SIDE <= value <= MAX_RENDER_SIDE):
            raise ValueError(f"{name} must be an integer in [{MIN_RENDER_SIDE}, {MAX_RENDER_SIDE}] (pixels); "
                             f"got {value!r}")
    if width * height > MAX_RENDER_PIXELS:
        raise ValueError(f"render_width x render_height must be at most {MAX_RENDER_PIXELS} pixels (2048 x 2048: "
                         f"a frame's memory); got {width} x {height} = {width * height}")


class Pushes:
    """The pushes of one episode: impulses of ``impulse`` N·s on the pelvis, horizontal, in a
    direction drawn uniformly, at times after ``start_time`` whose gaps are drawn from 0.5 to
    1.5 x ``interval``. Each is a force of impulse / dt held for one physics step."""

    def __init__(self, rng: np.random.Generator, impulse: float, interval: float, start_time: float,
                 physics_hz: int) -> None:
        self.rng, self.impulse, self.interval, self.hz = rng, impulse, interval, physics_hz
        self.done: list[dict[str, float]] = []
        """The pushes so far: time (s), direction (rad from +x), impulse (N·s)."""
        self._time = start_time
        self.next_substep = self._draw()

    def _draw(self) -> int:
        self._time += self.interval * float(self.rng.uniform(0.5, 1.5))
        return int(math.ceil(self._time * self.hz))

    def force(self) -> list[float]:
        """The push due now: its horizontal force (N, world axes) for one physics step, recorded;
        the next one is drawn. Each engine applies it to the pelvis's centre of mass."""
        angle = float(self.rng.uniform(0.0, 2.0 * math.pi))
        force = self.impulse * self.hz
        self.done.append({"time": self.next_substep / self.hz, "direction": angle, "impulse": self.impulse})
        self.next_substep = self._draw()
        return [force * math.cos(angle), force * math.sin(angle), 0.0]


ENGINE_HOOKS = ("_check_engine", "_connect", "_disconnect", "_build_world", "_injury_tally", "_simulate",
                "_read_body", "_whole_body_com", "_pelvis_motion", "_pelvis_quaternion", "_engine_warning", "_contacts",
                "rgb_frame", "_draw_window", "_muscle_step_energy", "_muscle_state")
"""The methods an engine's env fills in (the module docstring's table), every other one being
:class:`HumanoidCrawlBodyEnv`'s own. ``_draw_window`` only where ``render_mode="human"`` is accepted,
``_muscle_step_energy`` and ``_muscle_state`` only where ``actuation="muscle"`` is."""


class InjuryMeter(Protocol):
    """What an engine's injury tally gives the env (:mod:`.injury` names the terms and prices)."""

    head: float
    """N·s, the head's contact impulse above the threshold so far."""
    back: float
    """J, the friction work on the back and trunk so far."""

    @property
    def total(self) -> float:
        """N·m·s, the priced sum of the two terms."""
        ...

    def after_step(self) -> None:
        """Tally the physics step just taken."""
        ...


class HumanoidCrawlBodyEnv(gym.Env, EzPickle):
    """HumanoidCrawl-v0's manual, for both engines: what follows holds on PyBullet
    (:class:`~.env.HumanoidCrawlEnv`, the default) and MuJoCo
    (:class:`~.mujoco_env.HumanoidCrawlMujocoEnv`) alike; each engine's env adds its own
    Rendering, Closing and Determinism (and MuJoCo what it measures differently). This class
    holds no engine: the engine hooks are listed in :mod:`.body_env`.

    ## Description
    The simulated humanoid of Rosen (2008), "Evolving Motion Controllers for Articulated
    Robots" (§2.1): 16 capsules in 15 rigid bodies, joined by 6 hinge-2 joints (neck, waist,
    both shoulders, both hips) and 8 hinge joints (elbows, wrists, knees, ankles), giving 20
    torque motors of equal strength. It stands on a flat plane with friction under gravity
    and is free to fall, crawl, roll or walk: the task is to move its centre of mass as far
    as possible for as little energy as possible. The body is 1.75 m and 70 kg, proportioned
    after Winter (2009); see :mod:`humanoid_crawl_env.anthropometry`.

    ## Action Space
    ``Box(-1, 1, (20,), float32)``. Motor ``i`` receives torque ``action[i] x strength[i]``
    (N·m; 50 N·m at every motor by default), held for every physics substep of the control
    step. Out-of-range values are clipped to [-1, 1]; an action of the wrong shape or with a
    NaN or infinity raises ``ValueError``. Positive is flexion / abduction / lateral bend to
    the right; the same value on a left/right pair is a mirror-symmetric torque.

    | index | motor | joint | kind | limits (deg) |
    |---|---|---|---|---|
    | 0 | waist_flexion | waist | hinge-2 | -30 .. 90 |
    | 1 | waist_lateral | waist | hinge-2 | -35 .. 35 |
    | 2 | neck_flexion | neck | hinge-2 | -50 .. 60 |
    | 3 | neck_lateral | neck | hinge-2 | -40 .. 40 |
    | 4, 8 | left/right_shoulder_flexion | shoulder | hinge-2 | -50 .. 180 |
    | 5, 9 | left/right_shoulder_abduction | shoulder | hinge-2 | -30 .. 170 |
    | 6, 10 | left/right_elbow_flexion | elbow | hinge | 0 .. 150 |
    | 7, 11 | left/right_wrist_flexion | wrist | hinge | -80 .. 80 |
    | 12, 16 | left/right_hip_flexion | hip | hinge-2 | -30 .. 120 |
    | 13, 17 | left/right_hip_abduction | hip | hinge-2 | -30 .. 50 |
    | 14, 18 | left/right_knee_flexion | knee | hinge | 0 .. 150 |
    | 15, 19 | left/right_ankle_dorsiflexion | ankle | hinge | -50 .. 30 |

    ``humanoid_crawl_env.MOTORS`` holds the full table (axes, limits in rad, mirror partner).

    ## Observation Space
    ``Box(-inf, inf, (53,), float32)`` (``(59,)`` with ``contact_sensors=True``):

    | index | observation | unit |
    |---|---|---|
    | 0 .. 19 | joint angles, motor order | rad |
    | 20 .. 39 | joint velocities, motor order | rad/s |
    | 40 .. 43 | pelvis orientation, quaternion (x, y, z, w) | - |
    | 44 .. 46 | pelvis linear velocity (world x, y, z) | m/s |
    | 47 .. 49 | pelvis angular velocity (world x, y, z) | rad/s |
    | 50 | centre-of-mass height | m |
    | 51, 52 | phase clock sin(2 pi f t), cos(2 pi f t), f = ``phase_frequency`` | - |
    | 53 .. 58 | only with ``contact_sensors=True``: ground contact of head, left hand, right hand, left foot, right foot, back (pelvis or chest), 1 or 0 | - |

    Without ``contact_sensors`` the shape is (53,), as in every release before it; with it, (59,).

    ## Rewards
    ``reward = reward_progress + reward_energy`` where ``reward_progress`` is the step's
    change in ``distance`` (m; zero before ``start_time``) and ``reward_energy =
    -energy_weight x step_energy``. Summed over an episode it is
    ``distance - energy_weight x energy``. Open-loop evolution uses the paper's fitness
    instead, read from ``info``.

    ## Info (every step)
    | key | meaning | unit |
    |---|---|---|
    | ``time`` | simulated time since reset | s |
    | ``distance`` | planar displacement of the centre of mass from the start point (0 before ``start_time``) | m |
    | ``energy`` | sum over physics steps and motors of abs(torque) x physics_dt since reset (§3) | N·m·s |
    | ``efficiency`` | distance / (energy + k) (§3) | m/(N·m·s) |
    | ``step_energy`` | this step's share of ``energy`` | N·m·s |
    | ``reward_progress``, ``reward_energy`` | the reward's two terms | m |
    | ``com`` | whole-body centre of mass (x, y, z), mass-weighted over all links | m |
    | ``start_point`` | planar (x, y) of the centre of mass at ``start_time`` (on a slope: in the slope's plane), or None before it | m |
    | ``diverged`` | whether the physics diverged (always present: False from ``reset()`` and every sane step) | - |
    | ``divergence_reason`` | only when ``diverged``: what was exceeded, one line, e.g. ``"pelvis speed 1.2e+05 m/s above 50 m/s at t = 7.10 s"`` | - |
    | ``termination_reason`` | only when ``terminated``: why (the ``divergence_reason``) | - |
    | ``start_heading``, ``heading`` | the pelvis's heading (:func:`~.directed.pelvis_heading`) averaged over the last ``heading_window``, at ``start_time`` and at the last step (None before ``start_time``) | rad from +x, counter-clockwise |
    | ``yaw_change`` | the averaged heading's change since ``start_time``, unwrapped (counter-clockwise positive) | rad |
    | ``body_forward``, ``body_left`` | the centre of mass's displacement from the start point along the start heading and to its left | m |
    | ``forwards``, ``backwards``, ``sideways_left``, ``sideways_right``, ``turn_left``, ``turn_right`` | the directed objectives, max(0, progress) / (energy + k) (:mod:`humanoid_crawl_env.directed`) | m or rad per N·m·s (per J under muscles) |

    With ``injury=True`` (§4, "penalizing injury"; :mod:`humanoid_crawl_env.injury`), also:

    | key | meaning | unit |
    |---|---|---|
    | ``injury_head`` | contact impulse on the head and neck above 1000 N (resting or pressing it down gives less; a fall's blow more) | N·s |
    | ``injury_back`` | friction work on the back and trunk (chest, pelvis): sliding on them, not resting | J |
    | ``injury`` | 100 x ``injury_head`` + 1 x ``injury_back``, on the energy's scale | N·m·s |
    | ``safe_efficiency`` | distance / (energy + k + ``injury_weight`` x injury) | m/(N·m·s) |

    With ``actuation="muscle"`` (MuJoCo only), also ``metabolic_energy`` (J, the same as
    ``energy``, which is metabolic there: Minetti & Alexander 1997, :mod:`.muscles`) and
    ``mechanical_energy`` (N·m·s, the paper's sum of abs(torque) x dt over the torques the
    muscles make at the joints); ``efficiency`` is distance / (energy + k) with k in J
    (:data:`DEFAULT_METABOLIC_K`).

    ## Bodies (§4)
    The default body is the paper's: 20 torque motors of equal strength. ``joint_strength="human"``
    gives each motor its human joint's peak torque (:mod:`.human_strength`, cited per value);
    ``joint_springs`` adds passive joint torques at every physics step, never charged as energy
    (:mod:`.joint_springs`); ``actuation="muscle"`` (``engine="mujoco"``) drives the joints with 46
    MuJoCo muscles on tendons, 6 of them biarticular (:mod:`.muscles`): the action is then ``Box(0, 1, (46,))``, one
    excitation per muscle, and the observation ends with the 46 tendon lengths (m), lengthening
    velocities (m/s) and activations (0..1), ``(191,)`` (``(197,)`` with ``contact_sensors``).

    ## Starting State
    Standing upright at the origin facing +x, every joint at 0 rad and at rest, 5 mm above
    the ground under it; with ``start_noise``, joint angles (and velocities) get uniform noise
    drawn from ``self.np_random``. The default is none (the paper's trials are deterministic, §2.3).

    ## Varied environments (§4)
    Every keyword below is off by default, so the default env is the paper's flat,
    deterministic problem. What they draw comes from ``reset(seed=...)``'s generator, in this
    order: friction, the rough ground, start angles, start velocities, the pushes; so every
    episode is bit-identical for a seed. ``env.unwrapped.scenario`` says what was drawn.

    | keyword | default | accepted | meaning |
    |---|---|---|---|
    | ``start_noise`` | 0.0 | number in [0, pi], or [rad, rad/s] with rad/s in [0, 100] | uniform noise of up to this many rad on each starting joint angle (and rad/s on each velocity) |
    | ``terrain`` | ``"flat"`` | ``"flat"``, ``"rough"``, ``"slope"`` | the ground (:mod:`humanoid_crawl_env.terrain`) |
    | ``rough_amplitude`` | 0.03 | 0 < m <= 0.3 | rough ground: heights span 0 to 2x this (a foot is 7 cm high) |
    | ``rough_wavelength`` | 1.0 | 0.2 <= m <= 10 | rough ground: typical distance between bumps (about a stride); a new patch per seed |
    | ``slope_degrees`` | 5.0 | -30 .. 30 | slope: degrees, positive uphill along +x; distance is measured in the slope's plane |
    | ``friction_range`` | None | None, or [low, high], 0 <= low <= high <= 10 | friction drawn uniformly per episode, instead of ``friction`` |
    | ``pushes`` | 0.0 | 0 <= N·s <= 200 | horizontal impulses of this size on the pelvis, in random directions, after ``start_time`` |
    | ``push_interval`` | 4.0 | 0.5 <= s <= 1e6 | mean time between pushes (each gap 0.5 to 1.5 x it); shorter would be a wind, not shoves (:data:`MIN_PUSH_INTERVAL`) |
    | ``injury`` | False | True, False | tally injury into ``info`` (costs contact queries every physics step) |
    | ``injury_weight`` | 1.0 | 0 .. 1e6 | the weight of injury in ``safe_efficiency`` |

    ## Episode End
    Falling over does not end the episode (crawling is the point). ``truncated`` after 20 s
    (1200 control steps) by the ``TimeLimit`` that registration adds; with another
    ``control_hz`` pass ``max_episode_steps = seconds x control_hz`` to ``gymnasium.make``.
    ``terminated`` only if the physics diverges: after every control step the state is checked,
    and the first step whose state is no body's ends the episode with ``terminated=True``,
    ``info["diverged"] = True`` and ``info["divergence_reason"]`` (= ``info["termination_reason"]``),
    one line saying what was exceeded and when. No body's state is (:mod:`.divergence`): a
    non-finite pelvis position or velocity (or, in :meth:`step`, any non-finite observation), a
    pelvis faster than ``MAX_PELVIS_SPEED`` (50 m/s, four times a sprinter's top speed), a pelvis
    farther from where it stood at reset than 50 m/s x the time since; on MuJoCo also its own
    instability warnings (``mjWARN_BADQPOS``, ``mjWARN_BADQVEL``, ``mjWARN_BADQACC``: NaN or a huge
    value). That step pays no progress (its reward is only ``reward_energy``, whose energy is
    tallied), and ``distance``, ``efficiency`` and ``start_point`` keep what the last sane step
    gave (``com`` and the observation are the diverged state's), so a harness can report the
    trial as diverged without taking its numbers for a result (:meth:`play` keeps less: see it).
    A step after it (Gymnasium leaves that undefined) says the same again and tallies only energy.

    ## Arguments
    Every keyword is checked when the env is made: a value outside its range is refused with a
    ``ValueError`` of one line naming the keyword, the value and the accepted range, before any
    physics engine or renderer sees it.

    | keyword | default | accepted | meaning |
    |---|---|---|---|
    | ``render_mode`` | None | None, ``"rgb_array"``, ``"human"`` | ``"rgb_array"`` (frames, no display needed) or ``"human"`` (a window at real time; PyBullet only): the engine's Rendering |
    | ``physics_hz`` | 240 | integer, 240 .. 2400 | physics steps per second; below 240 the results depend on the integrator (:data:`MIN_PHYSICS_HZ`, measured) |
    | ``control_hz`` | 60 | integer, 10 .. ``physics_hz``, dividing ``physics_hz`` | actions per second |
    | ``friction`` | 0.8 | 0 .. 10 | coefficient of friction of body-plane contacts |
    | ``joint_strength`` | 50.0 | 0 .. 1000 N·m each | N·m at every motor; ``"human"`` (per-joint human peaks, :mod:`.human_strength`); or 20 numbers, or {joint or motor name: N·m} |
    | ``joint_springs`` | None | None, ``"human"``, {joint or motor: [N·m/rad, N·m·s/rad]} | passive joint torques added at every physics step, never charged as energy (:mod:`.joint_springs`) |
    | ``actuation`` | ``"torque"`` | ``"torque"``, ``"muscle"`` | the paper's torque motors, or MuJoCo's muscles (``engine="mujoco"`` only; :mod:`.muscles`) |
    | ``muscle_forces`` | None (``"gait2392"``) | None, ``"gait2392"``, ``"joint_strength"``, {muscle name: N in [0, 1e5]} | with ``actuation="muscle"``: the peak isometric forces, from OpenSim's gait2392 scaled to our body (the muscles it lacks: from ``joint_strength``), or all from ``joint_strength``, or single muscles laid over the default (:mod:`.muscle_strength`) |
    | ``muscle_fibres`` | None (``"myoleg"``) | None, ``"swept"``, ``"gait2392"``, ``"myoleg"`` | with ``actuation="muscle"``: the fibre lengths: each tendon's swept range mapped to 0.75 .. 1.05 of an optimal length; OpenSim gait2392's fibre lengths scaled by its own rule to our tendons (they stop the hip and knee short); or MyoSuite MyoLeg's fitted operating ranges and force-length curves over our swept ranges; the muscles a model lacks keep the swept (:mod:`.muscle_fibres`) |
    | ``energy_weight`` | 1e-4 | finite, >= 0 | m per N·m·s charged by the reward (per J of metabolic energy under muscles) |
    | ``efficiency_k`` | 1000.0 | finite, > 0 | N·m·s, the k of distance / (energy + k) (J under muscles: :data:`DEFAULT_METABOLIC_K`) |
    | ``start_time`` | 2.0 | finite, >= 0 | s; when the start point and the start heading are taken (§2.4) |
    | ``turn_translation_weight`` | 1.0 | finite, >= 0 | rad per m charged on the turn objectives for the planar displacement (:data:`~.directed.DEFAULT_TURN_TRANSLATION_WEIGHT`) |
    | ``heading_window`` | 1.0 | finite, >= 0 | s the pelvis's heading is averaged over, one gait cycle (:data:`~.directed.DEFAULT_HEADING_WINDOW`; 0: the instant) |
    | ``phase_frequency`` | 1.0 | finite | Hz of the observation's phase clock |
    | ``self_collision`` | True | True, False | whether body parts collide with each other (not with neighbours) |
    | ``contact_sensors`` | False | True, False | append the ground contact of head, hands, feet and back to the observation (6 entries of 1 or 0; for closed-loop controllers, §4's "sensor input nodes"); one contact query per control step |
    | ``reset_noise_scale`` | 0.0 | 0 .. pi | Gymnasium's name for ``start_noise``'s angles (give one of the two) |
    | ``start_noise``, ``terrain``, ... | off | the table above | the varied environments above |
    | ``render_width``, ``render_height`` | 320, 240 | integers, 16 .. 4096 each, at most 2048 x 2048 pixels in all | pixels of ``rgb_array`` frames (:data:`MAX_RENDER_PIXELS`: a frame's memory) |
    | ``engine`` | ``"pybullet"`` | ``"pybullet"``, ``"mujoco"`` | ``gym.make`` only (:mod:`.engines`): ``"mujoco"`` gives the same body, layout and tally on MuJoCo (:class:`~.mujoco_env.HumanoidCrawlMujocoEnv`; needs the ``mujoco`` package; every keyword but ``render_mode="human"``) |

    ## Rendering
    ``render_mode="rgb_array"``: ``render()`` returns a ``render_height x render_width x 3``
    uint8 frame (:meth:`rgb_frame`) from a camera following the centre of mass, 3 m away, 20
    degrees above it. ``render_mode="human"``: a window at real time (PyBullet's GUI; MuJoCo
    refuses it by name). Which renderer draws, and what each needs, is the engine's (its env's
    Rendering). ``metadata["render_fps"]`` is ``control_hz`` = ``1 / dt``.

    ## Time
    ``dt`` is the simulated seconds one ``step()`` advances, ``1 / control_hz`` (1/60 s), as in
    Gymnasium's MuJoCo envs (``timestep x frame_skip``); ``physics_dt`` is one physics step,
    ``1 / physics_hz`` (1/240 s), and ``frame_skip = physics_hz / control_hz`` physics steps
    make one ``step()``. The energy tally integrates over physics steps (``physics_dt``).

    ## Closing
    ``close()`` closes the engine (twice is fine); ``reset()`` after it connects again and
    works as on a new env; ``step()``, ``play()``, ``play_policy()`` and ``render()`` after it
    say to reset first.

    ## Determinism
    Every draw comes from ``reset(seed=...)``'s generator and each reset rebuilds the world, so
    after ``reset(seed=s)`` the same actions give bit-identical observations, rewards and info
    in either engine (the two engines' numbers differ: they are two integrators). Each env owns
    its own engine (its env's Determinism says how).

    ## Engines
    ``gym.make("humanoid_crawl_env:HumanoidCrawl-v0", engine=...)`` (:mod:`.engines`) picks the
    class: ``"pybullet"`` (the default, the paper's problem: :class:`~.env.HumanoidCrawlEnv`)
    or ``"mujoco"`` (the twin: :class:`~.mujoco_env.HumanoidCrawlMujocoEnv`), which take the
    same keywords, checked by the same code here, and give the same spaces, reward and
    ``info`` keys.

    ## Version History
    * v0: initial release.
    """

    render_markers: tuple = ()
    """Markers (:class:`~.render_markers.Marker`: a ring and a pole on the ground) drawn on
    ``rgb_array`` frames only, never in the simulated world (:mod:`.render_markers`); set it
    between steps, e.g. to a course's waypoints. Empty by default."""
    render_distance: float = 3.0
    """m from the following camera to the centre of mass on ``rgb_array`` frames (3 m shows the
    body; a course's waypoints, metres apart, want 6 or so). Rendering only."""

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 60}

    def __init__(
        self,
        render_mode: str | None = None,
        physics_hz: int = 240,
        control_hz: int = 60,
        friction: float = DEFAULT_FRICTION,
        joint_strength: StrengthSpec = DEFAULT_STRENGTH,
        energy_weight: float = DEFAULT_ENERGY_WEIGHT,
        efficiency_k: float = DEFAULT_EFFICIENCY_K,
        start_time: float = DEFAULT_START_TIME,
        phase_frequency: float = 1.0,
        self_collision: bool = True,
        reset_noise_scale: float = 0.0,
        render_width: int = 320,
        render_height: int = 240,
        start_noise: float | Sequence[float] = 0.0,
        terrain: str = "flat",
        rough_amplitude: float = DEFAULT_ROUGH_AMPLITUDE,
        rough_wavelength: float = DEFAULT_ROUGH_WAVELENGTH,
        slope_degrees: float = DEFAULT_SLOPE_DEGREES,
        friction_range: Sequence[float] | None = None,
        pushes: float = 0.0,
        push_interval: float = DEFAULT_PUSH_INTERVAL,
        injury: bool = False,
        injury_weight: float = 1.0,
        contact_sensors: bool = False,
        actuation: str = "torque",
        joint_springs: SpringSpec = None,
        muscle_forces: ForceSpec = None,
        turn_translation_weight: float = DEFAULT_TURN_TRANSLATION_WEIGHT,
        heading_window: float = DEFAULT_HEADING_WINDOW,
        muscle_fibres: FibreSpec = None,
    ) -> None:
        EzPickle.__init__(
            self, render_mode, physics_hz, control_hz, friction, joint_strength, energy_weight,
            efficiency_k, start_time, phase_frequency, self_collision, reset_noise_scale,
            render_width, render_height, start_noise, terrain, rough_amplitude, rough_wavelength,
            slope_degrees, friction_range, pushes, push_interval, injury, injury_weight, contact_sensors,
            actuation, joint_springs, muscle_forces, turn_translation_weight, heading_window, muscle_fibres,
        )
        if not isinstance(actuation, str) or actuation not in ACTUATIONS:
            raise ValueError(f"actuation must be one of {', '.join(map(repr, ACTUATIONS))}; got {actuation!r}")
        self.actuation = actuation
        """``"torque"`` (the paper's motors) or ``"muscle"`` (:data:`ACTUATIONS`)."""
        if muscle_forces is not None and actuation != "muscle":
            raise ValueError("muscle_forces needs actuation='muscle' (the torque body has no muscles)")
        if muscle_fibres is not None and actuation != "muscle":
            raise ValueError("muscle_fibres needs actuation='muscle' (the torque body has no muscles)")
        self.muscle_fibres = check_muscle_fibres(muscle_fibres) if actuation == "muscle" else None
        """The fibre-length preset of the muscles (:mod:`.muscle_fibres`), or None for the torque body."""
        if render_mode not in (None, *RENDER_MODES):  # an engine may lack one: its _check_engine says so
            raise ValueError(f"render_mode must be None, 'human' or 'rgb_array'; got {render_mode!r}")
        _check_rates(physics_hz, control_hz)
        _check_render_size(render_width, render_height)
        for name, value, non_negative in (("friction", friction, False), ("energy_weight", energy_weight, True),
                                          ("efficiency_k", efficiency_k, True), ("start_time", start_time, True),
                                          ("reset_noise_scale", reset_noise_scale, True),
                                          ("phase_frequency", phase_frequency, False),
                                          ("turn_translation_weight", turn_translation_weight, True),
                                          ("heading_window", heading_window, True)):
            if not _is_number(value):
                raise ValueError(f"{name} must be a number; got {value!r}")
            if not math.isfinite(value) or (non_negative and value < 0):
                raise ValueError(f"{name} must be a finite number{' >= 0' if non_negative else ''}; got {value!r}")
        if not 0 <= friction <= MAX_FRICTION:
            raise ValueError(f"friction must be a number in [0, {MAX_FRICTION:g}]; got {friction!r}")
        if efficiency_k == 0:
            raise ValueError(f"efficiency_k must be a finite number > 0 (N·m·s: it keeps distance / (energy + k) "
                             f"finite, §3); got {efficiency_k!r}")
        if not isinstance(self_collision, (bool, np.bool_)):
            raise ValueError(f"self_collision must be True or False; got {self_collision!r}")
        if not isinstance(contact_sensors, (bool, np.bool_)):
            raise ValueError(f"contact_sensors must be True or False; got {contact_sensors!r}")
        self.contact_sensors = bool(contact_sensors)
        """Whether the observation ends with the :data:`CONTACT_GROUPS` ground contacts."""

        self.render_mode = render_mode
        self.physics_hz, self.control_hz = int(physics_hz), int(control_hz)
        self.frame_skip = self.physics_hz // self.control_hz
        self.physics_dt = 1.0 / self.physics_hz
        """Simulated seconds of one physics step."""
        self.dt = self.frame_skip * self.physics_dt
        """Simulated seconds of one ``step()`` (Gymnasium's MuJoCo convention: timestep x frame_skip)."""
        self.metadata = {**self.metadata, "render_fps": self.control_hz}
        self.strength = strengths(joint_strength)
        """N·m per motor (the motors' strength; with muscles, the peak joint torque their forces derive from)."""
        self.joint_strength_spec = joint_strength if isinstance(joint_strength, str) else None
        self.springs: JointSprings | None = make_springs(joint_springs)
        """The passive joint springs and dampers, or None (the paper's body)."""
        self.muscle_forces: np.ndarray | None = None
        """N, each muscle's peak isometric force (``actuation="muscle"``), muscle order (set once the
        engine has accepted the muscles: deriving them sweeps the tendons in MuJoCo)."""
        self.energy_weight = float(energy_weight)
        self.efficiency_k = float(efficiency_k)
        """The k of distance / (energy + k): N·m·s, or J under muscles (:data:`DEFAULT_METABOLIC_K`)."""
        self.start_time = float(start_time)
        self.phase_frequency = float(phase_frequency)
        self.turn_translation_weight = float(turn_translation_weight)
        self.heading_window = float(heading_window)
        self.reset_noise_scale = float(reset_noise_scale)
        self.render_width, self.render_height = int(render_width), int(render_height)

        if actuation == "muscle":  # excitations, one per muscle (:mod:`.muscles`)
            self.action_space = spaces.Box(0.0, 1.0, (NUM_MUSCLES,), np.float32)
        else:
            self.action_space = spaces.Box(-1.0, 1.0, (NUM_MOTORS,), np.float32)
        obs_size = OBS_SIZE + (len(CONTACT_GROUPS) if self.contact_sensors else 0)
        obs_size += 3 * NUM_MUSCLES if actuation == "muscle" else 0
        self.observation_space = spaces.Box(-np.inf, np.inf, (obs_size,), np.float32)

        self._friction, self._self_collision = float(friction), bool(self_collision)
        self._check_variations(start_noise, reset_noise_scale, terrain, rough_amplitude, rough_wavelength,
                               slope_degrees, friction_range, pushes, push_interval, injury, injury_weight)
        self._check_engine()
        if actuation == "muscle":
            human = isinstance(joint_strength, str) and joint_strength == "human"
            self.muscle_forces = muscle_peak_forces(self.strength, human, muscle_forces)
        self._connected = False
        """Whether this env's engine is open (:meth:`_connect`; False after :meth:`close`)."""
        self._connect()
        self._connected = True
        self.scenario: dict[str, Any] = {}
        """What this episode drew or stands on: friction, terrain (and slope), the pushes so far."""
        self._pushes: Pushes | None = None
        self._injury: InjuryMeter | None = None
        self._ground = self._new_world()
        """This episode's ground (its axes measure the distance)."""
        self._tally = EpisodeTally(self.start_time, self.efficiency_k, axes=self._ground.axes)
        self._heading = HeadingTally(self.start_time, self.heading_window)
        self._substeps = 0
        """Physics steps since reset."""
        self._mechanical_energy = 0.0
        """N·m·s since reset of the muscles' joint torques (``actuation="muscle"``; the engine adds to it)."""
        self._com = np.zeros(3)
        self._wall_clock: float | None = None
        self._pelvis_start = self._pelvis_motion()[0]
        """Where the pelvis stood at reset (m): the divergence check's start point."""
        self._divergence: str | None = None
        """Why this episode diverged (:meth:`_check_divergence`), or None while it has not."""

    def _check_variations(self, start_noise: Any, reset_noise_scale: float, terrain: Any, rough_amplitude: Any,
                          rough_wavelength: Any, slope_degrees: Any, friction_range: Any, pushes: Any,
                          push_interval: Any, injury: Any, injury_weight: Any) -> None:
        """Check the varied-environment keywords, one clear error each; keep them on ``self``."""
        noise = start_noise if isinstance(start_noise, (list, tuple, np.ndarray)) else [start_noise]
        limits = (MAX_START_NOISE_RAD, MAX_START_NOISE_RAD_S)
        if not 1 <= len(noise) <= 2 or not all(_is_number(x) and math.isfinite(x) and 0 <= x <= limit
                                               for x, limit in zip(noise, limits)):
            raise ValueError(f"start_noise must be a number in [0, pi] (rad on the starting joint angles) or "
                             f"[rad, rad/s] with rad in [0, pi] and rad/s in [0, {MAX_START_NOISE_RAD_S:g}] "
                             f"(angles and velocities); got {start_noise!r}")
        if reset_noise_scale > MAX_START_NOISE_RAD:
            raise ValueError(f"reset_noise_scale must be in [0, pi] (rad on the starting joint angles); "
                             f"got {reset_noise_scale!r}")
        if reset_noise_scale > 0 and noise[0] > 0:
            raise ValueError("give start_noise or reset_noise_scale (its Gymnasium name), not both")
        self.start_noise = (float(noise[0]) or float(reset_noise_scale), float(noise[1]) if len(noise) == 2 else 0.0)
        if terrain not in TERRAINS:
            raise ValueError(f"terrain must be one of {', '.join(map(repr, TERRAINS))}; got {terrain!r}")
        for name, value, lo, hi, low_open in (("rough_amplitude", rough_amplitude, 0.0, 0.3, True),
                                              ("rough_wavelength", rough_wavelength, 0.2, 10.0, False),
                                              ("slope_degrees", slope_degrees, -30.0, 30.0, False),
                                              ("pushes", pushes, 0.0, MAX_PUSH, False),
                                              ("injury_weight", injury_weight, 0.0, 1e6, False),
                                              ("push_interval", push_interval, MIN_PUSH_INTERVAL, MAX_PUSH_INTERVAL,
                                               False)):
            if not (_is_number(value) and lo <= value <= hi and not (low_open and value == lo)):
                raise ValueError(f"{name} must be a number in {'(' if low_open else '['}{lo:g}, {hi:g}]; got {value!r}")
        if friction_range is not None:
            ok = isinstance(friction_range, (list, tuple, np.ndarray)) and len(friction_range) == 2 and \
                all(_is_number(x) and 0 <= x <= MAX_FRICTION for x in friction_range) and \
                friction_range[0] <= friction_range[1]
            if not ok:
                raise ValueError(f"friction_range must be [low, high] with 0 <= low <= high <= {MAX_FRICTION:g}, "
                                 f"or None; got {friction_range!r}")
            friction_range = (float(friction_range[0]), float(friction_range[1]))
        if not isinstance(injury, (bool, np.bool_)):
            raise ValueError(f"injury must be True or False; got {injury!r}")
        self.terrain, self.rough_amplitude, self.rough_wavelength = terrain, float(rough_amplitude), float(rough_wavelength)
        self.slope_degrees, self.friction_range = float(slope_degrees), friction_range
        self.pushes, self.push_interval = float(pushes), float(push_interval)
        self.injury, self.injury_weight = bool(injury), float(injury_weight)

    def _check_open(self, method: str) -> None:
        if not self._connected:
            raise RuntimeError(f"{method}() after close(): call reset() first, which reconnects the env")

    def _new_world(self) -> Ground:
        """A fresh world for an episode, and its draws from ``self.np_random``, in this order:
        friction, the rough ground and the start noise (the engine's :meth:`_build_world`, which
        draws the noise by :meth:`_draw_start_noise`), the pushes' own generator. Sets the
        pushes, the injury tally and :attr:`scenario`; returns the ground."""
        rng = self.np_random
        friction = self._friction if self.friction_range is None else float(rng.uniform(*self.friction_range))
        ground = self._build_world(friction)
        self._pushes = None
        if self.pushes > 0:
            self._pushes = Pushes(np.random.default_rng(int(rng.integers(2**63))), self.pushes, self.push_interval,
                                  self.start_time, self.physics_hz)
        self._injury = self._injury_tally() if self.injury else None
        self.scenario = {"friction": friction, "terrain": self.terrain}
        if self.terrain == "slope":
            self.scenario["slope_degrees"] = self.slope_degrees
        if self._pushes is not None:
            self.scenario["pushes"] = self._pushes.done
        return ground

    def _draw_start_noise(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        """This episode's start noise from ``self.np_random``: the 20 joint angles' (rad), then the
        20 joint velocities' (rad/s), motor order; None for a part whose noise is off (nothing drawn)."""
        rng, (angle_noise, velocity_noise) = self.np_random, self.start_noise
        angles = rng.uniform(-angle_noise, angle_noise, NUM_MOTORS) if angle_noise > 0 else None
        velocities = rng.uniform(-velocity_noise, velocity_noise, NUM_MOTORS) if velocity_noise > 0 else None
        return angles, velocities

    # -- Gymnasium API ---------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if not self._connected:  # closed: connect again, as a new env would
            self._connect()
            self._connected = True
        self._ground = self._new_world()
        self._substeps = 0
        self._mechanical_energy = 0.0
        self._tally = EpisodeTally(self.start_time, self.efficiency_k, axes=self._ground.axes)
        self._heading = HeadingTally(self.start_time, self.heading_window)
        obs = self._observe(forward_kinematics=True)
        self._pelvis_start, self._divergence = self._pelvis_motion()[0], None
        self._wall_clock = None
        info = self._info(0.0, 0.0, 0.0)
        if self.render_mode == "human":
            self.render()
        return obs, info

    def _torques(self, action: Any) -> np.ndarray:
        """The controls of one action: checked (numbers, one per motor or muscle, finite); for
        motors clipped to [-1, 1] and scaled by their strength (torques, N·m), for muscles clipped
        to [0, 1] (excitations)."""
        a = np.asarray(action)
        muscle = self.actuation == "muscle"
        if a.dtype.kind not in "fiu":
            raise ValueError("action must be numbers in " + ("[0, 1] (each muscle's excitation)" if muscle else
                             "[-1, 1] (a fraction of each motor's strength)") + f"; got {a.dtype}")
        a = np.asarray(a, dtype=np.float64)
        n, names = (NUM_MUSCLES, MUSCLE_NAMES) if muscle else (NUM_MOTORS, MOTOR_NAMES)
        if a.shape != (n,):
            raise ValueError(f"Action dimension mismatch. Expected ({n},), found {a.shape}: the action has "
                             f"one value per {'muscle' if muscle else 'motor'}, {n} {'muscles' if muscle else 'motors'}")
        if not np.isfinite(a).all():
            raise ValueError(f"action must be finite; NaN or infinity at {'muscles' if muscle else 'motors'} "
                             f"{[names[i] for i in np.flatnonzero(~np.isfinite(a))]}")
        return self._scale_actions(a)

    def _scale_actions(self, a: np.ndarray) -> np.ndarray:
        """Checked actions (float64, the last axis one per motor or muscle) as controls: torques
        (N·m, clipped to [-1, 1] x strength) or excitations (clipped to [0, 1])."""
        if self.actuation == "muscle":
            return np.minimum(np.maximum(a, 0.0), 1.0)
        torques = np.minimum(np.maximum(a, -1.0), 1.0)  # clip, without np.clip's overhead
        torques *= self.strength
        return torques

    def _step_energy(self, controls: np.ndarray) -> float:
        """The energy of the control step just simulated with ``controls``: the paper's sum of
        abs(torque) x dt (N·m·s, §3), or under muscles the metabolic energy the engine tallied (J)."""
        if self.actuation == "muscle":
            return self._muscle_step_energy()
        return step_energy(controls, self.physics_dt, self.frame_skip)

    def _muscle_step_energy(self) -> float:
        """J, the metabolic energy of the last control step (an engine with muscles fills this in)."""
        raise NotImplementedError

    def step(self, action):
        self._check_open("step")
        torques = self._torques(action)
        self._simulate(torques.tolist())
        energy = self._step_energy(torques)
        obs = self._observe()
        terminated = self._check_divergence(math.isfinite(self._state_sum)) is not None
        if terminated:  # the state is no body's: pay nothing for it, but count the energy spent
            progress = 0.0
            self._tally.energy += energy
        else:
            now = self._substeps / self.physics_hz
            progress = self._tally.record(now, self._com, energy)
            self._heading.record(now, pelvis_heading(self._pelvis_quaternion()))
        reward_energy = -self.energy_weight * energy
        info = self._info(progress, reward_energy, energy)
        if terminated:
            info["termination_reason"] = self._divergence
        if self.render_mode == "human":
            self.render()
        return obs, progress + reward_energy, terminated, False, info

    def play(self, actions: np.ndarray) -> tuple[bool, dict[str, Any]]:
        """Step a whole open-loop action sequence, shape (n, 20), from the current state.

        Returns ``(terminated, measures)``: the ``time``, ``distance``, ``energy``,
        ``efficiency``, ``com``, ``start_point``, the directed objectives and their measures
        (``heading``, ``yaw_change``, ``body_forward``, ...; the pelvis's orientation is read every
        control step from ``start_time - heading_window``, to unwrap and average the heading) (and the injury keys, with
        ``injury=True``) that ``info`` holds after the same n calls
        of :meth:`step`, bit for bit, without building the n observations and infos that an
        open-loop controller never reads (they cost about a tenth of the physics). Actions
        are checked and clipped as in :meth:`step`. After every control step the pelvis is
        checked as :meth:`step` checks it (Episode End): the measures hold ``diverged`` and,
        when True, ``divergence_reason``, bit for bit what :meth:`step` would say, and a
        divergence ends it early with ``terminated``. Its ``time`` and ``energy`` are then
        those of the diverged step, as :meth:`step`'s; ``distance``, ``efficiency`` and
        ``start_point`` are the tally's as this method last recorded it, which, as it records
        only the start point and the end, is 0 m where one call plays the whole trial,
        where :meth:`step` holds the last sane step's: reading the centre of mass every step to
        keep that would cost about 2% of this loop, for trials a harness scores at its floor.
        Unlike :meth:`step` it reads no joint between, so a non-finite joint alone would go
        unseen; in both engines a joint's NaN reaches the pelvis within the same physics step.
        The per-step reward terms are not kept.
        """
        self._check_open("play")
        a = np.asarray(actions)
        if a.dtype.kind not in "fiu":
            raise ValueError(f"actions must be numbers in [-1, 1]; got {a.dtype}")
        a = np.asarray(a, dtype=np.float64)
        width = self.action_space.shape[0]
        if a.ndim != 2 or a.shape[1] != width:
            raise ValueError(f"actions must have shape (n, {width}); got {a.shape}")
        if not np.isfinite(a).all():
            raise ValueError("actions must be finite; NaN or infinity at steps "
                             f"{sorted(set(np.nonzero(~np.isfinite(a))[0].tolist()))[:10]}")
        torques = self._scale_actions(a)  # the very operations of step(), row by row
        tally, check_divergence, whole_body_com = self._tally, self._check_divergence, self._whole_body_com
        heading, quaternion = self._heading, self._pelvis_quaternion
        terminated = False
        for i, row in enumerate(torques):
            self._simulate(row.tolist())
            energy = self._step_energy(row)
            now = self._substeps / self.physics_hz
            if check_divergence() is not None:
                tally.energy += energy
                terminated = True
                break
            if i == len(torques) - 1 or (tally.start_point is None and now >= tally.start_time):
                tally.record(now, whole_body_com(), energy)  # the start point, and the end
            else:
                tally.energy += energy  # what record() adds; distance only needs the start and the end
            if now >= heading.record_from:  # the heading is unwrapped and averaged step by step
                heading.record(now, pelvis_heading(quaternion()))
        if not terminated:
            self._observe()
        return terminated, self._measures()

    def _measures(self) -> dict[str, Any]:
        """What :meth:`play` and :meth:`play_policy` return: the tally's keys of ``info``, and its
        ``diverged`` (and ``divergence_reason``)."""
        t = self._tally
        return {"time": self._substeps / self.physics_hz, "distance": t.distance, "energy": t.energy,
                "efficiency": t.efficiency, "com": self._com,
                "start_point": None if t.start_point is None else t.start_point.copy(), **self._injury_info(),
                **self._actuation_info(), **self._directed_info(), **self._divergence_info()}

    def _divergence_info(self) -> dict[str, Any]:
        if self._divergence is None:
            return {"diverged": False}
        return {"diverged": True, "divergence_reason": self._divergence}

    def _check_divergence(self, observation_finite: bool = True) -> str | None:
        """Why the state after the last control step is no body's (one line, kept for the rest
        of the episode), or None while every step's was sane: the pelvis and the engine's own
        warnings by :func:`~.divergence.divergence_reason`, then (from :meth:`step` and
        :meth:`play_policy`, which build it) a non-finite observation."""
        if self._divergence is None:
            now = self._substeps / self.physics_hz
            position, velocity = self._pelvis_motion()
            reason = divergence_reason(position, velocity, self._pelvis_start, now, self._engine_warning())
            if reason is None and not observation_finite:
                reason = f"non-finite body state at t = {now:.2f} s"
            self._divergence = reason
        return self._divergence

    def play_policy(self, act: Callable[[np.ndarray, float], np.ndarray], steps: int,
                    observation: np.ndarray) -> tuple[bool, dict[str, Any]]:
        """Step a closed-loop controller ``act(observation, time)`` for ``steps`` control steps,
        from the current state and its ``observation`` (the one :meth:`reset` returned).

        Action ``i`` is ``act`` of the observation after step ``i - 1`` at ``time = i /
        control_hz``. Returns ``(terminated, measures)`` as :meth:`play`: what ``info`` holds
        after the same :meth:`step` calls, bit for bit (each action is checked, clipped and
        tallied as there, and the tally records every step as there), without the infos and
        rewards a controller never reads. A divergence is checked as in :meth:`step` and ends it
        early with ``terminated``, the measures holding ``diverged`` and ``divergence_reason``
        as :meth:`play`'s.
        """
        self._check_open("play_policy")
        tally, obs, terminated = self._tally, observation, False
        for i in range(steps):
            torques = self._torques(act(obs, i / self.control_hz))
            self._simulate(torques.tolist())
            energy = self._step_energy(torques)
            obs = self._observe()
            if self._check_divergence(math.isfinite(self._state_sum)) is not None:
                tally.energy += energy
                terminated = True
                break
            now = self._substeps / self.physics_hz
            tally.record(now, self._com, energy)
            self._heading.record(now, pelvis_heading(self._pelvis_quaternion()))
        return terminated, self._measures()

    def render(self) -> np.ndarray | None:
        self._check_open("render")
        if self.render_mode == "rgb_array":
            return self.rgb_frame()
        if self.render_mode == "human":
            self._draw_window()
        return None

    def close(self) -> None:
        if getattr(self, "_connected", False):
            self._connected = False
            self._disconnect()

    # -- the body's state, the tally's info --------------------------------------------------

    def _observe(self, forward_kinematics: bool = False) -> np.ndarray:
        """The observation of the current state (the manual's Observation Space); keeps the
        centre of mass in ``_com`` and the sum of every entry in ``_state_sum``."""
        kinematics, com = self._read_body(forward_kinematics)
        self._com = np.array(com)
        phase = 2.0 * math.pi * self.phase_frequency * self._substeps / self.physics_hz
        kinematics += (float(com[2]), math.sin(phase), math.cos(phase))
        if self.contact_sensors:
            kinematics += self._contacts()
        if self.actuation == "muscle":
            kinematics += self._muscle_state()
        self._state_sum = sum(kinematics) + float(com[0]) + float(com[1])  # NaN or inf if any entry is
        return np.array(kinematics, dtype=np.float32)

    def _info(self, progress: float, reward_energy: float, energy: float) -> dict[str, Any]:
        t = self._tally
        return {
            "time": self._substeps / self.physics_hz,
            "distance": t.distance,
            "energy": t.energy,
            "efficiency": t.efficiency,
            "step_energy": energy,
            "reward_progress": progress,
            "reward_energy": reward_energy,
            "com": self._com,  # a new array every step
            "start_point": None if t.start_point is None else t.start_point.copy(),
            **self._injury_info(),
            **self._actuation_info(),
            **self._directed_info(),
            **self._divergence_info(),
        }

    def _actuation_info(self) -> dict[str, float]:
        """Under muscles, both energies since reset: ``metabolic_energy`` (J, = ``energy``) and
        ``mechanical_energy`` (N·m·s: the paper's sum of abs(joint torque) x dt over the torques
        the muscles made at the joints); nothing for the torque motors."""
        if self.actuation != "muscle":
            return {}
        return {"metabolic_energy": self._tally.energy, "mechanical_energy": self._mechanical_energy}

    def _directed_info(self) -> dict[str, Any]:
        """The heading, the body-frame displacement and the directed objectives (:mod:`.directed`)."""
        t, h = self._tally, self._heading
        forward, left = body_displacement(t.start_point, t.point, h.start_heading)
        return {"start_heading": h.start_heading, "heading": h.heading, "yaw_change": h.yaw_change,
                "body_forward": forward, "body_left": left,
                **directed_fitnesses(forward, left, h.yaw_change, t.energy, t.k, self.turn_translation_weight)}

    def _injury_info(self) -> dict[str, float]:
        j = self._injury
        if j is None:
            return {}
        t = self._tally
        return {"injury_head": j.head, "injury_back": j.back, "injury": j.total,
                "safe_efficiency": safe_efficiency(t.distance, t.energy, j.total, t.k, self.injury_weight)}

    # -- engine hooks: each engine's env fills these in (the list in the module docstring) ------

    def _check_engine(self) -> None:
        """Refuse, in one line naming the keyword, a value this engine does not have (the
        keywords are checked and on ``self``; nothing is connected yet)."""
        raise NotImplementedError

    def _connect(self) -> None:
        """Open this env's own engine: at construction, and at a reset after :meth:`close`."""
        raise NotImplementedError

    def _disconnect(self) -> None:
        """Close the engine :meth:`_connect` opened (once per connection)."""
        raise NotImplementedError

    def _build_world(self, friction: float) -> Ground:
        """A fresh world for an episode: the ground (a rough patch drawn from ``self.np_random``),
        then the body standing on it, ``friction`` on its contacts with the ground, with the start
        noise of :meth:`_draw_start_noise` (drawn after the ground) on its joints. Returns the
        ground."""
        raise NotImplementedError

    def _injury_tally(self) -> InjuryMeter:
        """A new injury tally of the world just built (``injury=True``), at zero."""
        raise NotImplementedError

    def _simulate(self, torques: list[float]) -> None:
        """One control step: ``frame_skip`` physics steps, each holding ``torques`` (N·m, motor
        order), applying the push due (``self._pushes``: :meth:`Pushes.force` at its
        ``next_substep``, on the pelvis's centre of mass for one physics step) and tallying
        injury after it (``self._injury``), where they are on; then ``_substeps += frame_skip``."""
        raise NotImplementedError

    def _read_body(self, forward_kinematics: bool = False) -> tuple[list[float], Sequence[float]]:
        """``(kinematics, com)``: the 20 joint angles (rad) and 20 joint velocities (rad/s), motor
        order, the pelvis quaternion (x, y, z, w), its centre of mass's linear velocity (m/s) and
        its angular velocity (rad/s), world axes, as one list of floats; and the whole-body centre
        of mass (m). ``forward_kinematics``: the state was set by hand (reset), not by a step."""
        raise NotImplementedError

    def _whole_body_com(self) -> Sequence[float]:
        """The whole-body centre of mass (m) of the current state."""
        raise NotImplementedError

    def _pelvis_motion(self) -> tuple[Sequence[float], Sequence[float]]:
        """The pelvis's position (m) and linear velocity (m/s), world axes, as the divergence
        check reads them."""
        raise NotImplementedError

    def _pelvis_quaternion(self) -> Sequence[float]:
        """The pelvis's orientation quaternion (x, y, z, w), world axes, as the observation holds it."""
        raise NotImplementedError

    def _engine_warning(self) -> str | None:
        """The engine's own word that its state is unstable, e.g. ``"QACC unstable
        (mjWARN_BADQACC)"``, or None."""
        raise NotImplementedError

    def _contacts(self) -> list[float]:
        """1.0 for each of :data:`CONTACT_GROUPS` touching the ground after the last physics step
        (a contact point at zero or negative separation), else 0.0."""
        raise NotImplementedError

    def _muscle_state(self) -> list[float]:
        """Under muscles: every muscle's length (m), then lengthening velocity (m/s), then
        activation (0..1), muscle order (an engine with muscles fills this in)."""
        raise NotImplementedError

    def rgb_frame(self) -> np.ndarray:
        """(height, width, 3) uint8 frame from a camera following the centre of mass."""
        raise NotImplementedError

    def _draw_window(self) -> None:
        """Show the current state in the ``human`` window, at real time."""
        raise NotImplementedError
