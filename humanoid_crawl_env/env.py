"""HumanoidCrawl-v0: the humanoid of Rosen (2008) on a friction plane, in PyBullet."""

from __future__ import annotations

import math
import os
import sys
import time as _time
import weakref
from typing import Any

import gymnasium as gym
import numpy as np
import pybullet as p
from gymnasium import spaces
from gymnasium.utils import EzPickle

from .body import DEFAULT_STRENGTH, MOTOR_NAMES, NUM_MOTORS, Humanoid, StrengthSpec, strengths
from .tally import DEFAULT_EFFICIENCY_K, DEFAULT_START_TIME, EpisodeTally, step_energy

OBS_SIZE = 2 * NUM_MOTORS + 4 + 3 + 3 + 1 + 2
DEFAULT_ENERGY_WEIGHT = 1e-4
"""m per N·m·s: the reward's price of energy. A moderate gait spends ~10^4 N·m·s in 20 s,
so this charges it ~1 m, the same order as the distance it covers: neither term swamps
the other. The paper has no reward, only the fitness; this weight is ours."""
DEFAULT_FRICTION = 0.8
"""Coefficient of friction of every body-plane contact (rubber on concrete is ~0.6 to 0.9).
The paper says only "a flat plane with friction" (§2.1)."""


def _has_display() -> bool:
    """Whether a GUI window can open; PyBullet kills the process when it cannot."""
    return sys.platform in ("darwin", "win32") or bool(os.environ.get("DISPLAY"))


_window_holder: weakref.ref | None = None
"""The env that holds this process's one PyBullet GUI window (PyBullet allows one GUI
connection per process), or None."""


def _window_holder_env() -> HumanoidCrawlEnv | None:
    env = _window_holder() if _window_holder is not None else None
    return env if env is not None and env._client is not None else None


class HumanoidCrawlEnv(gym.Env, EzPickle):
    """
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
    ``Box(-inf, inf, (53,), float32)``:

    | index | observation | unit |
    |---|---|---|
    | 0 .. 19 | joint angles, motor order | rad |
    | 20 .. 39 | joint velocities, motor order | rad/s |
    | 40 .. 43 | pelvis orientation, quaternion (x, y, z, w) | - |
    | 44 .. 46 | pelvis linear velocity (world x, y, z) | m/s |
    | 47 .. 49 | pelvis angular velocity (world x, y, z) | rad/s |
    | 50 | centre-of-mass height | m |
    | 51, 52 | phase clock sin(2 pi f t), cos(2 pi f t), f = ``phase_frequency`` | - |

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
    | ``start_point`` | planar (x, y) of the centre of mass at ``start_time``, or None before it | m |
    | ``termination_reason`` | only when ``terminated``: why | - |

    ## Starting State
    Standing upright at the origin facing +x, every joint at 0 rad and at rest; with
    ``reset_noise_scale > 0``, joint angles get uniform noise of that many rad drawn from
    ``self.np_random``. The default is 0 (the paper's trials are deterministic, §2.3).

    ## Episode End
    Falling over does not end the episode (crawling is the point). ``truncated`` after 20 s
    (1200 control steps) by the ``TimeLimit`` that registration adds; with another
    ``control_hz`` pass ``max_episode_steps = seconds x control_hz`` to ``gymnasium.make``.
    ``terminated`` only if the physics blows up (a non-finite state), with
    ``info["termination_reason"]``.

    ## Arguments
    | keyword | default | meaning |
    |---|---|---|
    | ``render_mode`` | None | ``"rgb_array"`` (ER_TINY_RENDERER, no display or GPU needed) or ``"human"`` (PyBullet GUI) |
    | ``physics_hz`` | 240 | physics steps per second |
    | ``control_hz`` | 60 | actions per second; must divide ``physics_hz`` |
    | ``friction`` | 0.8 | coefficient of friction of body-plane contacts |
    | ``joint_strength`` | 50.0 | N·m at every motor; or 20 numbers, or {joint or motor name: N·m} |
    | ``energy_weight`` | 1e-4 | m per N·m·s charged by the reward |
    | ``efficiency_k`` | 1000.0 | N·m·s, the k of distance / (energy + k) |
    | ``start_time`` | 2.0 | s; when the start point is taken (§2.4) |
    | ``phase_frequency`` | 1.0 | Hz of the observation's phase clock |
    | ``self_collision`` | True | whether body parts collide with each other (not with neighbours) |
    | ``reset_noise_scale`` | 0.0 | rad of uniform noise on the starting joint angles |
    | ``render_width``, ``render_height`` | 320, 240 | pixels of ``rgb_array`` frames |

    ## Rendering
    ``render_mode="rgb_array"``: ``render()`` returns a ``render_height x render_width x 3``
    frame from a camera following the centre of mass (PyBullet's ``ER_TINY_RENDERER``: no
    display or GPU). ``render_mode="human"``: the PyBullet GUI at real time; it needs a display
    (``DISPLAY``; a virtual one such as ``xvfb-run`` will do), else a clear ``RuntimeError``.
    PyBullet allows **one GUI window per process**: a ``human`` env made while another one holds
    the window runs its physics without a window, with a warning naming the limit (this is
    what lets Gymnasium's ``check_env`` pass for a ``human`` env: it makes a second env per
    render mode while the first is open); the window goes to the next ``human`` env made after
    the holder is closed. ``metadata["render_fps"]`` is ``control_hz`` = ``1 / dt``.

    ## Time
    ``dt`` is the simulated seconds one ``step()`` advances, ``1 / control_hz`` (1/60 s), as in
    Gymnasium's MuJoCo envs (``timestep x frame_skip``); ``physics_dt`` is one physics step,
    ``1 / physics_hz`` (1/240 s), and ``frame_skip = physics_hz / control_hz`` physics steps
    make one ``step()``. The energy tally integrates over physics steps (``physics_dt``).

    ## Closing
    ``close()`` disconnects the PyBullet client (twice is fine); ``reset()`` after it connects
    again and works as on a new env; ``step()`` after it says to reset first.

    ## Determinism
    PyBullet runs with ``deterministicOverlappingPairs=1`` and each reset rebuilds the world,
    so after ``reset(seed=s)`` the same actions give bit-identical observations,
    rewards and info, in any process. Each env owns its own PyBullet client.

    ## Version History
    * v0: initial release.
    """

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
    ) -> None:
        EzPickle.__init__(
            self, render_mode, physics_hz, control_hz, friction, joint_strength, energy_weight,
            efficiency_k, start_time, phase_frequency, self_collision, reset_noise_scale,
            render_width, render_height,
        )
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None, 'human' or 'rgb_array'; got {render_mode!r}")
        for name, value in (("physics_hz", physics_hz), ("control_hz", control_hz)):
            if not isinstance(value, (int, np.integer)) or value <= 0:
                raise ValueError(f"{name} must be a positive integer (Hz); got {value!r}")
        if physics_hz % control_hz:
            raise ValueError(f"control_hz ({control_hz}) must divide physics_hz ({physics_hz})")
        for name, value in (("friction", friction), ("energy_weight", energy_weight),
                            ("efficiency_k", efficiency_k), ("start_time", start_time),
                            ("reset_noise_scale", reset_noise_scale)):
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a finite number >= 0; got {value!r}")
        if efficiency_k == 0:
            raise ValueError("efficiency_k must be > 0: it keeps distance / (energy + k) finite (§3)")
        if not isinstance(self_collision, (bool, np.bool_)):
            raise ValueError(f"self_collision must be True or False; got {self_collision!r}")
        for name, value in (("friction", friction), ("energy_weight", energy_weight), ("efficiency_k", efficiency_k),
                            ("start_time", start_time), ("reset_noise_scale", reset_noise_scale),
                            ("phase_frequency", phase_frequency)):
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
                raise ValueError(f"{name} must be a number; got {value!r}")

        self.render_mode = render_mode
        self.physics_hz, self.control_hz = int(physics_hz), int(control_hz)
        self.frame_skip = self.physics_hz // self.control_hz
        self.physics_dt = 1.0 / self.physics_hz
        """Simulated seconds of one physics step."""
        self.dt = self.frame_skip * self.physics_dt
        """Simulated seconds of one ``step()`` (Gymnasium's MuJoCo convention: timestep x frame_skip)."""
        self.metadata = {**self.metadata, "render_fps": self.control_hz}
        self.strength = strengths(joint_strength)
        self.energy_weight = float(energy_weight)
        self.efficiency_k = float(efficiency_k)
        self.start_time = float(start_time)
        self.phase_frequency = float(phase_frequency)
        self.reset_noise_scale = float(reset_noise_scale)
        self.render_width, self.render_height = int(render_width), int(render_height)

        self.action_space = spaces.Box(-1.0, 1.0, (NUM_MOTORS,), np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, (OBS_SIZE,), np.float32)

        self._friction, self._self_collision = float(friction), bool(self_collision)
        if render_mode == "human" and not _has_display():
            raise RuntimeError("render_mode='human' opens the PyBullet GUI, which needs a display "
                               "(DISPLAY is not set); use render_mode='rgb_array' for frames without one, "
                               "or run under a virtual display (xvfb-run)")
        self._client: int | None = None
        self._connect()
        self.humanoid = self._build_world()
        self._tally = EpisodeTally(self.start_time, self.efficiency_k)
        self._substeps = 0
        self._com = np.zeros(3)
        self._wall_clock: float | None = None

    def _connect(self) -> None:
        """A PyBullet client of this env's own: the GUI for ``human`` if this process's one
        window is free, else DIRECT."""
        global _window_holder
        self._has_window = False
        if self.render_mode == "human":
            holder = _window_holder_env()
            if holder is None:
                self._has_window = True
            else:
                gym.logger.warn("PyBullet allows one GUI window per process, and another HumanoidCrawl-v0 env "
                                "holds it: this render_mode='human' env runs without a window (close the other "
                                "env first to see this one)")
        self._client = p.connect(p.GUI if self._has_window else p.DIRECT)
        if self._has_window:
            _window_holder = weakref.ref(self)
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=self._client)

    def _check_open(self, method: str) -> None:
        if self._client is None:
            raise RuntimeError(f"{method}() after close(): call reset() first, which reconnects the env")

    # -- Gymnasium API ---------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if self._client is None:  # closed: connect again, as a new env would
            self._connect()
        self.humanoid = self._build_world()
        if self.reset_noise_scale > 0:
            noise = self.np_random.uniform(-self.reset_noise_scale, self.reset_noise_scale, NUM_MOTORS)
            for i, q in enumerate(noise):
                p.resetJointState(self.humanoid.body, i, float(q), 0.0, physicsClientId=self._client)
        self._substeps = 0
        self._tally = EpisodeTally(self.start_time, self.efficiency_k)
        obs = self._observe(forward_kinematics=True)
        self._wall_clock = None
        info = self._info(0.0, 0.0, 0.0)
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action):
        self._check_open("step")
        a = np.asarray(action)
        if a.dtype.kind not in "fiu":
            raise ValueError(f"action must be numbers in [-1, 1] (a fraction of each motor's strength); got {a.dtype}")
        a = np.asarray(a, dtype=np.float64)
        if a.shape != (NUM_MOTORS,):
            raise ValueError(f"Action dimension mismatch. Expected ({NUM_MOTORS},), found {a.shape}: the action has "
                             f"one value per motor, {NUM_MOTORS} motors")
        if not np.isfinite(a).all():
            raise ValueError(f"action must be finite; NaN or infinity at motors "
                             f"{[MOTOR_NAMES[i] for i in np.flatnonzero(~np.isfinite(a))]}")
        torques = np.minimum(np.maximum(a, -1.0), 1.0)  # clip, without np.clip's overhead
        torques *= self.strength
        self._simulate(torques.tolist())
        energy = step_energy(torques, self.physics_dt, self.frame_skip)
        obs = self._observe()
        terminated = not math.isfinite(self._state_sum)
        if terminated:  # the state is garbage: pay nothing for it, but count the energy spent
            progress = 0.0
            self._tally.energy += energy
        else:
            progress = self._tally.record(self._substeps / self.physics_hz, self._com, energy)
        reward_energy = -self.energy_weight * energy
        info = self._info(progress, reward_energy, energy)
        if terminated:
            info["termination_reason"] = "physics blew up: non-finite body state"
        if self.render_mode == "human":
            self.render()
        return obs, progress + reward_energy, terminated, False, info

    def play(self, actions: np.ndarray) -> tuple[bool, dict[str, Any]]:
        """Step a whole open-loop action sequence, shape (n, 20), from the current state.

        Returns ``(terminated, measures)``: the ``time``, ``distance``, ``energy``,
        ``efficiency``, ``com`` and ``start_point`` that ``info`` holds after the same n calls
        of :meth:`step`, bit for bit, without building the n observations and infos that an
        open-loop controller never reads (they cost about a tenth of the physics). Actions
        are checked and clipped as in :meth:`step`; a blow-up (a non-finite pelvis position)
        ends it early with ``terminated``. The per-step reward terms are not kept.
        """
        self._check_open("play")
        a = np.asarray(actions)
        if a.dtype.kind not in "fiu":
            raise ValueError(f"actions must be numbers in [-1, 1]; got {a.dtype}")
        a = np.asarray(a, dtype=np.float64)
        if a.ndim != 2 or a.shape[1] != NUM_MOTORS:
            raise ValueError(f"actions must have shape (n, {NUM_MOTORS}); got {a.shape}")
        if not np.isfinite(a).all():
            raise ValueError("actions must be finite; NaN or infinity at steps "
                             f"{sorted(set(np.nonzero(~np.isfinite(a))[0].tolist()))[:10]}")
        torques = np.minimum(np.maximum(a, -1.0), 1.0)  # the very operations of step(), row by row
        torques *= self.strength
        tally, body, client = self._tally, self.humanoid.body, self._client
        terminated = False
        for i, row in enumerate(torques):
            self._simulate(row.tolist())
            energy = step_energy(row, self.physics_dt, self.frame_skip)
            now = self._substeps / self.physics_hz
            if not math.isfinite(sum(p.getBasePositionAndOrientation(body, physicsClientId=client)[0])):
                tally.energy += energy
                terminated = True
                break
            if i == len(torques) - 1 or (tally.start_point is None and now >= tally.start_time):
                tally.record(now, self.humanoid.read_state()[1], energy)  # the start point, and the end
            else:
                tally.energy += energy  # what record() adds; distance only needs the start and the end
        if not terminated:
            self._observe()
        return terminated, {"time": self._substeps / self.physics_hz, "distance": tally.distance,
                            "energy": tally.energy, "efficiency": tally.efficiency, "com": self._com,
                            "start_point": None if tally.start_point is None else tally.start_point.copy()}

    def render(self):
        self._check_open("render")
        if self.render_mode == "rgb_array":
            return self.rgb_frame()
        if self.render_mode == "human" and self._has_window:
            p.resetDebugVisualizerCamera(3.0, 45.0, -20.0, self._com.tolist(), physicsClientId=self._client)
            now = _time.perf_counter()  # keep the GUI at real time
            if self._wall_clock is not None:
                _time.sleep(max(0.0, self._wall_clock + 1.0 / self.control_hz - now))
            self._wall_clock = _time.perf_counter()
        return None

    def close(self) -> None:
        global _window_holder
        if getattr(self, "_client", None) is not None:
            try:
                p.disconnect(physicsClientId=self._client)
            except p.error:
                pass
            self._client = None
            if getattr(self, "_has_window", False):
                _window_holder = None

    # -- internals -------------------------------------------------------------------------

    def _build_world(self) -> Humanoid:
        """A fresh world with the humanoid standing. Rebuilt at every reset: PyBullet's
        restoreState keeps contact caches from before, so a restored episode is not bit-identical
        to a fresh one; a rebuild (about 10 ms, ~1% of a 20 s trial) is."""
        c = {"physicsClientId": self._client}
        p.resetSimulation(**c)
        p.setPhysicsEngineParameter(fixedTimeStep=self.physics_dt, deterministicOverlappingPairs=1, **c)
        p.setGravity(0, 0, -9.81, **c)
        return Humanoid(self._client, friction=self._friction, self_collision=self._self_collision)

    def _simulate(self, torques: list[float]) -> None:
        """Hold the torques for one control step: TORQUE_CONTROL lasts one physics step, so set it every substep."""
        body, joints, client = self.humanoid.body, self.humanoid.joint_indices, self._client
        for _ in range(self.frame_skip):
            p.setJointMotorControlArray(body, joints, p.TORQUE_CONTROL, forces=torques, physicsClientId=client)
            p.stepSimulation(physicsClientId=client)
        self._substeps += self.frame_skip

    def _observe(self, forward_kinematics: bool = False) -> np.ndarray:
        kinematics, com = self.humanoid.read_state(forward_kinematics)
        self._com = np.array(com)
        phase = 2.0 * math.pi * self.phase_frequency * self._substeps / self.physics_hz
        kinematics += (com[2], math.sin(phase), math.cos(phase))
        self._state_sum = sum(kinematics) + com[0] + com[1]  # NaN or inf if any entry is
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
        }

    def rgb_frame(self) -> np.ndarray:
        """(height, width, 3) uint8 frame from a camera following the centre of mass."""
        c = {"physicsClientId": self._client}
        view = p.computeViewMatrixFromYawPitchRoll(self._com.tolist(), 3.0, 45.0, -20.0, 0.0, 2, **c)
        proj = p.computeProjectionMatrixFOV(60.0, self.render_width / self.render_height, 0.05, 50.0, **c)
        _, _, rgba, _, _ = p.getCameraImage(self.render_width, self.render_height, view, proj,
                                            renderer=p.ER_TINY_RENDERER, **c)
        return np.asarray(rgba, dtype=np.uint8).reshape(self.render_height, self.render_width, 4)[:, :, :3]
