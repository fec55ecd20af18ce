"""HumanoidCrawl-v0 on PyBullet: the humanoid of Rosen (2008) on a friction plane.

:class:`HumanoidCrawlEnv` is the engine-neutral :class:`~.body_env.HumanoidCrawlBodyEnv` with
PyBullet filling in its engine hooks. The keyword bounds and constants of the body env
(``OBS_SIZE``, ``CONTACT_GROUPS``, ``MIN_PHYSICS_HZ``, ...) are importable from here too.
"""

from __future__ import annotations

import os
import sys
import time as _time
import weakref
from collections.abc import Sequence

import gymnasium as gym
import numpy as np
import pybullet as p

from .body import NUM_MOTORS, Humanoid
from .body_env import (CONTACT_GROUPS, DEFAULT_ENERGY_WEIGHT, DEFAULT_FRICTION, DEFAULT_PUSH_INTERVAL,  # noqa: F401
                       ENGINE_LACKS, ENGINES, MAX_FRICTION, MAX_PHYSICS_HZ, MAX_PUSH, MAX_PUSH_INTERVAL,
                       MAX_RENDER_PIXELS, MAX_RENDER_SIDE, MAX_START_NOISE_RAD, MAX_START_NOISE_RAD_S,
                       MIN_CONTROL_HZ, MIN_PHYSICS_HZ, MIN_PUSH_INTERVAL, MIN_RENDER_SIDE, OBS_SIZE,
                       HumanoidCrawlBodyEnv, Pushes)
from .injury import InjuryTally
from .terrain import Ground, build_ground


def _has_display() -> bool:
    """Whether a GUI window can open; PyBullet kills the process when it cannot."""
    return sys.platform in ("darwin", "win32") or bool(os.environ.get("DISPLAY"))


_window_holder: weakref.ref | None = None
"""The env that holds this process's one PyBullet GUI window (PyBullet allows one GUI
connection per process), or None."""


def _window_holder_env() -> HumanoidCrawlEnv | None:
    env = _window_holder() if _window_holder is not None else None
    return env if env is not None and env._client is not None else None


class HumanoidCrawlEnv(HumanoidCrawlBodyEnv):
    """HumanoidCrawl-v0 on PyBullet, the default engine and the paper's problem:
    ``gym.make("humanoid_crawl_env:HumanoidCrawl-v0")``.

    The manual, every table of it (Description, Action Space, Observation Space, Rewards, Info,
    Starting State, Varied environments, Episode End, Arguments, Time), is
    :class:`~.body_env.HumanoidCrawlBodyEnv`'s, which this env derives from; what PyBullet
    adds to it:

    ## Engine
    The body is the URDF of :mod:`humanoid_crawl_env.anthropometry` (:class:`~.body.Humanoid`),
    its 20 motors in ``TORQUE_CONTROL`` set again at every physics step; the pelvis the divergence
    check reads is its centre of mass (the base link's). ``env.humanoid`` is this episode's body.

    ## Rendering
    ``render_mode="rgb_array"``: frames from PyBullet's ``ER_TINY_RENDERER`` (no display or
    GPU). ``render_mode="human"``: the PyBullet GUI at real time; it needs a display
    (``DISPLAY``; a virtual one such as ``xvfb-run -s -noreset`` will do: without ``-noreset``
    Xvfb resets when the last window closes, and a window opened during the reset hangs
    PyBullet), else a clear ``RuntimeError``.
    PyBullet allows **one GUI window per process**: a ``human`` env made while another one holds
    the window runs its physics without a window, with a warning naming the limit (this is
    what lets Gymnasium's ``check_env`` pass for a ``human`` env: it makes a second env per
    render mode while the first is open); the window goes to the next ``human`` env made after
    the holder is closed.

    ## Closing
    ``close()`` disconnects the PyBullet client (twice is fine); ``reset()`` after it connects
    again and works as on a new env; ``step()`` after it says to reset first.

    ## Determinism
    PyBullet runs with ``deterministicOverlappingPairs=1`` and each reset rebuilds the world,
    so after ``reset(seed=s)`` the same actions give bit-identical observations,
    rewards and info, in any process. Each env owns its own PyBullet client.
    """

    _client: int | None = None
    """This env's PyBullet client id, or None when closed."""
    _has_window: bool = False
    """Whether this env holds the process's one GUI window."""

    # -- the engine ------------------------------------------------------------------------------

    def _check_engine(self) -> None:
        if self.actuation == "muscle":
            raise ValueError("actuation='muscle' needs engine='mujoco': PyBullet has no muscle actuators or "
                             "spatial tendons (MuJoCo's Hill-type muscles are what the muscle body runs on); "
                             "on PyBullet use actuation='torque'")
        if self.render_mode == "human" and not _has_display():
            raise RuntimeError("render_mode='human' opens the PyBullet GUI, which needs a display "
                               "(DISPLAY is not set); use render_mode='rgb_array' for frames without one, "
                               "or run under a virtual display (xvfb-run)")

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


    def _disconnect(self) -> None:
        global _window_holder
        if self._client is not None:
            try:
                p.disconnect(physicsClientId=self._client)
            except p.error:
                pass
            self._client = None
            if self._has_window:
                _window_holder = None

    def _build_world(self, friction: float) -> Ground:
        """A fresh world with the humanoid standing (its draws: the rough ground, the start noise).
        Rebuilt at every reset: PyBullet's restoreState keeps contact caches from before, so a
        restored episode is not bit-identical to a fresh one; a rebuild (about 10 ms, ~1% of a
        20 s trial) is."""
        c = {"physicsClientId": self._client}
        if self._has_window:  # the GUI redraws after every body loaded unless told not to: 2.4 s a reset, not 0.1
            p.configureDebugVisualizer(p.COV_ENABLE_RENDERING, 0, **c)
        try:
            self.humanoid = self._build_bodies(friction, c)
        finally:
            if self._has_window:
                p.configureDebugVisualizer(p.COV_ENABLE_RENDERING, 1, **c)
        return self.humanoid.ground

    def _build_bodies(self, friction: float, c: dict[str, int]) -> Humanoid:
        p.resetSimulation(**c)
        p.setPhysicsEngineParameter(fixedTimeStep=self.physics_dt, deterministicOverlappingPairs=1, **c)
        p.setGravity(0, 0, -9.81, **c)
        ground = build_ground(self._client, self.terrain, rng=self.np_random, amplitude=self.rough_amplitude,
                              wavelength=self.rough_wavelength, slope_degrees=self.slope_degrees,
                              textured=self.render_mode is not None)
        humanoid = Humanoid(self._client, friction=friction, self_collision=self._self_collision, ground=ground)
        angles, velocities = self._draw_start_noise()
        if angles is not None or velocities is not None:
            q = angles if angles is not None else np.zeros(NUM_MOTORS)
            v = velocities if velocities is not None else np.zeros(NUM_MOTORS)
            for i in range(NUM_MOTORS):
                p.resetJointState(humanoid.body, i, float(q[i]), float(v[i]), **c)
        self._contact_groups = {humanoid.link_index(segment): g for g, segments in enumerate(CONTACT_GROUPS.values())
                                for segment in segments}
        """PyBullet link index -> its group's entry among the contact sensors."""
        return humanoid

    def _injury_tally(self) -> InjuryTally:
        humanoid = self.humanoid
        return InjuryTally(self._client, humanoid.body, humanoid.ground.bodies, humanoid.link_index("head"),
                           (humanoid.link_index("pelvis"), humanoid.link_index("chest")), self.physics_dt)

    def _contacts(self) -> list[float]:
        """1.0 for each of :data:`CONTACT_GROUPS` touching the ground after the last physics step, else 0.0."""
        touching = [0.0] * len(CONTACT_GROUPS)
        groups, body, client = self._contact_groups, self.humanoid.body, self._client
        for ground in self.humanoid.ground.bodies:
            for point in p.getContactPoints(bodyA=body, bodyB=ground, physicsClientId=client):
                group = groups.get(point[3])
                if group is not None and point[8] <= 0.0:  # touching: Bullet also lists points a few mm apart
                    touching[group] = 1.0
        return touching


    def _simulate(self, torques: list[float]) -> None:
        """Hold the torques for one control step: TORQUE_CONTROL lasts one physics step, so set it
        every substep (and push, and tally injury, where they are on)."""
        body, joints, client = self.humanoid.body, self.humanoid.joint_indices, self._client
        if self.springs is not None:
            self._simulate_with_springs(torques)
            return
        if self._pushes is None and self._injury is None:
            for _ in range(self.frame_skip):
                p.setJointMotorControlArray(body, joints, p.TORQUE_CONTROL, forces=torques, physicsClientId=client)
                p.stepSimulation(physicsClientId=client)
            self._substeps += self.frame_skip
            return
        pushes, injury = self._pushes, self._injury
        for k in range(self._substeps, self._substeps + self.frame_skip):
            p.setJointMotorControlArray(body, joints, p.TORQUE_CONTROL, forces=torques, physicsClientId=client)
            if pushes is not None and k >= pushes.next_substep:
                self._push(pushes)
            p.stepSimulation(physicsClientId=client)
            if injury is not None:
                injury.after_step()
        self._substeps += self.frame_skip

    def _simulate_with_springs(self, torques: list[float]) -> None:
        """:meth:`_simulate` with the passive joint torques (:mod:`.joint_springs`) of the joints'
        state before each physics step added to the motors' (explicitly, as Bullet integrates)."""
        body, joints, client, springs = self.humanoid.body, self.humanoid.joint_indices, self._client, self.springs
        pushes, injury, motor = self._pushes, self._injury, np.asarray(torques, dtype=np.float64)
        for k in range(self._substeps, self._substeps + self.frame_skip):
            states = p.getJointStates(body, joints, physicsClientId=client)
            passive = springs.torques([s[0] for s in states], [s[1] for s in states])
            p.setJointMotorControlArray(body, joints, p.TORQUE_CONTROL, forces=(motor + passive).tolist(),
                                        physicsClientId=client)
            if pushes is not None and k >= pushes.next_substep:
                self._push(pushes)
            p.stepSimulation(physicsClientId=client)
            if injury is not None:
                injury.after_step()
        self._substeps += self.frame_skip

    def _push(self, pushes: Pushes) -> None:
        """The push due now, on the pelvis's centre of mass, for the next physics step."""
        body, client = self.humanoid.body, self._client
        pos = p.getBasePositionAndOrientation(body, physicsClientId=client)[0]
        p.applyExternalForce(body, -1, pushes.force(), pos, p.WORLD_FRAME, physicsClientId=client)

    def _read_body(self, forward_kinematics: bool = False) -> tuple[list[float], tuple[float, float, float]]:
        return self.humanoid.read_state(forward_kinematics)

    def _whole_body_com(self) -> tuple[float, float, float]:
        return self.humanoid.read_state()[1]

    def _pelvis_motion(self) -> tuple[Sequence[float], Sequence[float]]:
        """The pelvis's position (m) and linear velocity (m/s), world axes, of its centre of mass."""
        body, client = self.humanoid.body, self._client
        return (p.getBasePositionAndOrientation(body, physicsClientId=client)[0],
                p.getBaseVelocity(body, physicsClientId=client)[0])

    def _pelvis_quaternion(self) -> tuple[float, float, float, float]:
        """The pelvis's orientation (x, y, z, w), of its centre of mass's frame (the base link's)."""
        return p.getBasePositionAndOrientation(self.humanoid.body, physicsClientId=self._client)[1]

    def _engine_warning(self) -> str | None:
        """None: PyBullet has no word of its own that its state is unstable."""
        return None

    def rgb_frame(self) -> np.ndarray:
        """(height, width, 3) uint8 frame from a camera following the centre of mass."""
        c = {"physicsClientId": self._client}
        view = p.computeViewMatrixFromYawPitchRoll(self._com.tolist(), self.render_distance, 45.0, -20.0, 0.0, 2, **c)
        proj = p.computeProjectionMatrixFOV(60.0, self.render_width / self.render_height, 0.05, 50.0, **c)
        _, _, rgba, _, _ = p.getCameraImage(self.render_width, self.render_height, view, proj,
                                            renderer=p.ER_TINY_RENDERER, **c)
        frame = np.asarray(rgba, dtype=np.uint8).reshape(self.render_height, self.render_width, 4)[:, :, :3]
        if self.render_markers:  # painted over the picture, through its camera: the world is untouched
            from .render_markers import paint_markers

            frame = paint_markers(frame, self.render_markers, view, proj)
        return frame

    def _draw_window(self) -> None:
        if not self._has_window:
            return
        p.resetDebugVisualizerCamera(3.0, 45.0, -20.0, self._com.tolist(), physicsClientId=self._client)
        now = _time.perf_counter()  # keep the GUI at real time
        if self._wall_clock is not None:
            _time.sleep(max(0.0, self._wall_clock + 1.0 / self.control_hz - now))
        self._wall_clock = _time.perf_counter()
