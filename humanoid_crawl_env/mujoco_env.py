"""``HumanoidCrawl-v0`` on MuJoCo: ``gym.make("humanoid_crawl_env:HumanoidCrawl-v0", engine="mujoco")``.

The same body (``assets/humanoid.xml``, the URDF's twin: :mod:`.mujoco_twin`), the same
action and observation layout, tally, reward and ``info`` keys, reset and determinism as the
PyBullet env; only the physics engine differs. Both are the engine-neutral
:class:`~.body_env.HumanoidCrawlBodyEnv` with their engine hooks filled in, so every check of
the arguments, the action and the reward, and the ``play`` and ``play_policy`` loops, are the
very same code.

The observation, term by term as PyBullet's: the 20 joint angles and velocities (MuJoCo's
hinge order is the motor table's), the pelvis orientation as a quaternion (x, y, z, w), the
linear velocity of the pelvis's centre of mass and its angular velocity, both in world axes
(MuJoCo keeps the free joint's angular velocity in the body's axes and its linear velocity at
the body's origin: both are converted), the whole-body centre of mass height, the phase, and
with ``contact_sensors`` the ground contacts of the same six groups (from MuJoCo's contacts).

Divergence is the body env's (its manual's Episode End; :mod:`.divergence`): every ``info``
has ``diverged``, and the first control step whose pelvis is non-finite, faster than 50 m/s or
farther from its start than 50 m/s x the time since ends the episode with ``diverged=True``,
``divergence_reason`` and ``termination_reason``, as do MuJoCo's own instability warnings
(:data:`INSTABILITY_WARNINGS`), e.g. ``"QACC unstable (mjWARN_BADQACC) at t = 7.10 s"``. Here the
pelvis is its frame's origin (the free joint's coordinates), in PyBullet its centre of mass.

What this engine has of the varied worlds so far: ``friction`` and ``friction_range``,
``start_noise`` (``reset_noise_scale``), ``terrain="slope"`` (the plane tilted, the body lifted
so no capsule starts below it, the distance in the slope's plane), ``terrain="rough"`` (the
very heights PyBullet's draws for a seed, as a MuJoCo heightfield on the plane) and
``pushes`` (the same draws, each a force on the pelvis's centre of mass for one physics
step), and ``injury`` (the same two terms and prices from MuJoCo's contact forces). Not yet:
``render_mode="human"`` (refused by name). ``rgb_array``
frames come from MuJoCo's own renderer, headless through EGL or OSMesa (``MUJOCO_GL``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .body import NUM_MOTORS
from .body_env import CONTACT_GROUPS, ENGINE_LACKS, HumanoidCrawlBodyEnv
from .mujoco_twin import build_model, mujoco, set_heights, whole_body_com
from .muscle_fibres import fibre_optimal_lengths, mujoco_fibres
from .muscles import MAX_SHORTENING_VELOCITY, NUM_MUSCLES, metabolic_powers, muscle_mjcf
from .injury import BACK_PRICE, HEAD_FORCE_THRESHOLD, HEAD_PRICE
from .terrain import ROUGH_HALF_SIZE, ROUGH_SAMPLES_PER_WAVELENGTH, Ground, rough_heights


INSTABILITY_WARNINGS: tuple[tuple[str, str, int], ...] = tuple(
    (quantity, f"mjWARN_BAD{quantity}", int(getattr(mujoco.mjtWarning, f"mjWARN_BAD{quantity}")))
    for quantity in ("QACC", "QVEL", "QPOS"))
"""MuJoCo's warnings that its state is unstable, as (quantity, warning name, index into
``data.warning``): mj_step raises them on a NaN or a value beyond 1e10 in the accelerations,
velocities or positions. Autoreset is off (:mod:`.mujoco_twin`), so the state stays as it
went and the env ends the episode as diverged; ``mj_resetData`` at reset clears the counters."""


class _Injury:
    """:class:`~.injury.InjuryTally`'s two terms from MuJoCo's contacts, after every physics step:
    the head's normal contact force above the threshold, and the friction work of the trunk's
    (pelvis, chest) contacts, |friction force . slip velocity| x dt, both against the ground."""

    def __init__(self, model: Any, data: Any, grounds: list[int], dt: float) -> None:
        self.model, self.data, self.grounds, self.dt = model, data, set(grounds), dt
        body = {name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) for name in ("head", "pelvis", "chest")}
        self.head_body, self.trunk = body["head"], {body["pelvis"], body["chest"]}
        self.head = 0.0
        self.back = 0.0
        self._force = np.zeros(6)
        self._jacp = np.zeros((3, model.nv))

    @property
    def total(self) -> float:
        return HEAD_PRICE * self.head + BACK_PRICE * self.back

    def after_step(self) -> None:
        model, data, force = self.model, self.data, self._force
        head_force = 0.0
        for i in range(data.ncon):
            contact = data.contact[i]
            if contact.geom1 in self.grounds:
                other = contact.geom2
            elif contact.geom2 in self.grounds:
                other = contact.geom1
            else:
                continue
            body = model.geom_bodyid[other]
            if body != self.head_body and body not in self.trunk:
                continue
            mujoco.mj_contactForce(model, data, i, force)  # normal, then two friction forces, in the contact frame
            if body == self.head_body:
                head_force += float(force[0])
                continue
            # the velocity after the step (as PyBullet's) of the body's material point at the contact
            mujoco.mj_jac(model, data, self._jacp, None, contact.pos, body)
            slip = self._jacp @ data.qvel
            frame = contact.frame.reshape(3, 3)
            self.back += abs(float(force[1] * (frame[1] @ slip) + force[2] * (frame[2] @ slip))) * self.dt
        if head_force > HEAD_FORCE_THRESHOLD:
            self.head += (head_force - HEAD_FORCE_THRESHOLD) * self.dt


class HumanoidCrawlMujocoEnv(HumanoidCrawlBodyEnv):
    """HumanoidCrawl-v0 with MuJoCo as the physics engine (see the module docstring).

    The manual is :class:`~.body_env.HumanoidCrawlBodyEnv`'s, every table of it: the same
    keywords and ranges (refused by the same code), spaces, rewards and ``info`` keys,
    ``diverged`` and ``divergence_reason`` included. Its Episode End holds with one more
    divergence: MuJoCo's own instability warnings (:data:`INSTABILITY_WARNINGS`), e.g.
    ``info["divergence_reason"] == "QACC unstable (mjWARN_BADQACC) at t = 7.10 s"``. What
    MuJoCo adds to it:

    ## Rendering
    ``render_mode="rgb_array"``: frames from MuJoCo's own renderer, headless through EGL or
    OSMesa (``MUJOCO_GL``; ``import humanoid_crawl_env`` sets ``egl`` without a display), else a
    ``RuntimeError`` saying what to install. ``render_mode="human"`` is refused by name.

    ## Closing
    ``close()`` frees the renderer; ``reset()`` after it builds the model again and works as
    on a new env; ``step()`` after it says to reset first.

    ## Determinism
    Each env owns its own model and data; each reset starts them from ``mj_resetData`` and
    this episode's draws, so after ``reset(seed=s)`` the same actions give bit-identical
    observations, rewards and info, in any process.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 60}
    """Only ``rgb_array`` (``"human"`` is refused by name, :meth:`_check_engine`), so that
    Gymnasium's ``check_env``, which makes an env for every mode listed here, passes."""

    _model: Any = None
    """This env's ``mujoco.MjModel`` (built by :meth:`_connect`)."""
    _renderer: Any = None
    """The ``mujoco.Renderer`` of ``rgb_array`` frames, made at the first frame; None when closed."""
    _heights_changed: bool = False
    """Whether this episode's rough patch is yet to reach the renderer."""

    # -- the engine ------------------------------------------------------------------------------

    def _check_engine(self) -> None:
        values = {"terrain": self.terrain, "injury": self.injury, "pushes": self.pushes}
        unsupported = [f"{k}={values.get(k)!r}" for k, lacking in ENGINE_LACKS["mujoco"].items()
                       if values.get(k) in lacking]
        unsupported += ["render_mode='human'"] if self.render_mode == "human" else []
        if unsupported:
            raise ValueError(f"engine='mujoco' does not have {', '.join(unsupported)} yet; it has every varied "
                             "world and render_mode='rgb_array' (or use engine='pybullet')")

    def _connect(self) -> None:
        slope = self.slope_degrees if self.terrain == "slope" else 0.0
        rough = None
        if self.terrain == "rough":  # the patch's grid is rough_heights' (the heights are drawn at reset)
            step = self.rough_wavelength / ROUGH_SAMPLES_PER_WAVELENGTH
            n = 2 * int(math.ceil(ROUGH_HALF_SIZE / step)) + 1
            rough = (n, (n - 1) / 2 * step, 2.0 * self.rough_amplitude)
        body_xml = None
        if self.actuation == "muscle":  # the muscles' forces and fibre lengths (:mod:`.muscle_fibres`)
            body_xml = muscle_mjcf(self.muscle_forces, *mujoco_fibres(self.muscle_fibres))
        self._model = build_model(self.physics_hz, self._friction, slope_degrees=slope, rough=rough, body_xml=body_xml)
        if self.actuation == "muscle":
            self._max_speed = MAX_SHORTENING_VELOCITY * fibre_optimal_lengths(self.muscle_fibres)
            """m/s, each muscle's maximal shortening speed (Minetti & Alexander's v_max)."""
            self._muscle_rows = (np.empty((self.frame_skip, self._model.na)), np.empty((self.frame_skip, self._model.nu)),
                           np.empty((self.frame_skip, NUM_MOTORS)))
            """A control step's activations, tendon velocities and joint torques, one row a physics
            step: kept as ``mj_step`` leaves them and tallied once the control step is done."""
        self._ground = Ground((), self.terrain, slope)
        self._grounds = [g for g in (mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_GEOM, name)
                                     for name in ("floor", "rough")) if g >= 0]
        if not self._self_collision:  # body-ground contacts only: (2 & 1) or (2 & 1) is 0 between body geoms
            body = [g for g in range(self._model.ngeom) if g not in self._grounds]
            self._model.geom_contype[body] = 2
        self._model.vis.global_.offwidth = max(self._model.vis.global_.offwidth, self.render_width)
        self._model.vis.global_.offheight = max(self._model.vis.global_.offheight, self.render_height)
        self._data = mujoco.MjData(self._model)
        self._pelvis = mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_BODY, "pelvis")
        self._contact_bodies = {mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_BODY, segment): g
                                for g, segments in enumerate(CONTACT_GROUPS.values()) for segment in segments}
        """MuJoCo body id -> its group's entry among the contact sensors."""

    def _disconnect(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def _build_world(self, friction: float) -> Ground:
        """The standing body (its draws: the rough ground, the start noise, in the PyBullet env's
        order)."""
        model, data, rng = self._model, self._data, self.np_random
        mujoco.mj_resetData(model, data)
        self._step_metabolic = 0.0
        model.geom_friction[self._grounds, 0] = friction
        if self.terrain == "rough":
            heights, xs = rough_heights(rng, self.rough_amplitude, self.rough_wavelength)
            set_heights(model, heights)
            self._ground = Ground((), "rough", heights=heights, xs=xs)
            self._heights_changed = True
        if self.terrain != "flat":
            self._stand_on_ground()
        angles, velocities = self._draw_start_noise()
        if angles is not None:
            data.qpos[7:7 + NUM_MOTORS] = angles
        if velocities is not None:
            data.qvel[6:6 + NUM_MOTORS] = velocities
        mujoco.mj_forward(model, data)
        return self._ground

    def _injury_tally(self) -> _Injury:
        return _Injury(self._model, self._data, self._grounds, self.physics_dt)

    def _stand_on_ground(self) -> None:
        """Lift the standing body by the most the ground rises under any capsule above the flat
        plane (as the PyBullet body: no capsule starts inside the slope)."""
        model, data, ground = self._model, self._data, self._ground
        mujoco.mj_kinematics(model, data)
        rise, flat = -math.inf, -math.inf
        for g in range(model.ngeom):
            if g in self._grounds:
                continue
            r, half = model.geom_size[g][0], model.geom_size[g][1]
            axis = data.geom_xmat[g].reshape(3, 3)[:, 2]
            ends = [data.geom_xpos[g] + s * half * axis for s in (-1.0, 1.0)]
            (x0, y0, z0), (x1, y1, _) = np.min(ends, axis=0) - r, np.max(ends, axis=0) + r
            rise = max(rise, ground.max_height(x0, y0, x1, y1) - z0)
            flat = max(flat, -z0)
        data.qpos[2] += max(rise - flat, 0.0)

    def _simulate(self, torques: list[float]) -> None:
        model, data, pushes, injury = self._model, self._data, self._pushes, self._injury
        data.ctrl[:] = torques
        if self.springs is not None or self.actuation == "muscle":
            self._simulate_body(pushes, injury)
            return
        if pushes is None and injury is None:
            for _ in range(self.frame_skip):
                mujoco.mj_step(model, data)
        else:
            for k in range(self._substeps, self._substeps + self.frame_skip):
                pushed = pushes is not None and k >= pushes.next_substep
                if pushed:
                    data.xfrc_applied[self._pelvis, :3] = pushes.force()
                mujoco.mj_step(model, data)
                if pushed:
                    data.xfrc_applied[self._pelvis, :3] = 0.0
                if injury is not None:
                    injury.after_step()
        self._substeps += self.frame_skip

    def _simulate_body(self, pushes: Any, injury: Any) -> None:
        """:meth:`_simulate` with the passive joint torques (:mod:`.joint_springs`, of the state
        before each physics step, in ``qfrc_applied``) and, under muscles, the tally of both
        energies after each physics step: metabolic (J, :func:`~.muscles.metabolic_powers` of the
        activations and tendon velocities ``mj_step`` leaves) and mechanical (N·m·s, abs of the
        muscles' joint torques, ``qfrc_actuator``)."""
        model, data, springs, dt = self._model, self._data, self.springs, self.physics_dt
        muscle = self.actuation == "muscle"
        if muscle:
            acts, speeds, torques = self._muscle_rows
            joint_torques = data.qfrc_actuator[6:6 + NUM_MOTORS]  # a view: it reads what each mj_step leaves
        for i, k in enumerate(range(self._substeps, self._substeps + self.frame_skip)):
            if springs is not None:
                data.qfrc_applied[6:6 + NUM_MOTORS] = springs.torques(data.qpos[7:7 + NUM_MOTORS],
                                                                      data.qvel[6:6 + NUM_MOTORS])
            pushed = pushes is not None and k >= pushes.next_substep
            if pushed:
                data.xfrc_applied[self._pelvis, :3] = pushes.force()
            mujoco.mj_step(model, data)
            if pushed:
                data.xfrc_applied[self._pelvis, :3] = 0.0
            if muscle:
                acts[i], speeds[i], torques[i] = data.act, data.actuator_velocity, joint_torques
            if injury is not None:
                injury.after_step()
        self._substeps += self.frame_skip
        if muscle:  # summed step by step in the order of the steps, as a running tally would
            metabolic = mechanical = 0.0
            for power, work in zip(metabolic_powers(acts, speeds, self.muscle_forces, self._max_speed).tolist(),
                                   np.abs(torques).sum(axis=1).tolist()):
                metabolic += power * dt
                mechanical += work * dt
            self._step_metabolic = metabolic
            self._mechanical_energy += mechanical

    def _muscle_step_energy(self) -> float:
        return self._step_metabolic

    def _muscle_state(self) -> list[float]:
        """Every muscle's tendon length (m), lengthening velocity (m/s) and activation (0..1)."""
        data = self._data
        return [*map(float, data.actuator_length), *map(float, data.actuator_velocity), *map(float, data.act)]

    def _read_body(self, forward_kinematics: bool = False) -> tuple[list[float], np.ndarray]:
        """As the hook says; ``forward_kinematics`` is moot (the centre of mass runs the kinematics)."""
        model, data, pelvis = self._model, self._data, self._pelvis
        com = whole_body_com(model, data)  # runs the kinematics of the current positions
        w, x, y, z = data.qpos[3:7]
        rotation = data.xmat[pelvis].reshape(3, 3)
        angular = rotation @ data.qvel[3:6]
        linear = data.qvel[0:3] + np.cross(angular, data.xipos[pelvis] - data.xpos[pelvis])
        kinematics = [*data.qpos[7:7 + NUM_MOTORS], *data.qvel[6:6 + NUM_MOTORS], x, y, z, w, *linear, *angular]
        return [float(v) for v in kinematics], com

    def _contacts(self) -> list[float]:
        """As the PyBullet env's: 1.0 for each contact group touching the ground, from MuJoCo's contacts."""
        touching = [0.0] * len(CONTACT_GROUPS)
        model, data, grounds, groups = self._model, self._data, self._grounds, self._contact_bodies
        for i in range(data.ncon):
            contact = data.contact[i]
            if contact.geom1 in grounds:
                other = contact.geom2
            elif contact.geom2 in grounds:
                other = contact.geom1
            else:
                continue
            group = groups.get(int(model.geom_bodyid[other]))
            if group is not None and contact.dist <= 0.0:
                touching[group] = 1.0
        return touching

    def _pelvis_motion(self) -> tuple[list[float], list[float]]:
        """The pelvis's position (m) and linear velocity (m/s), world axes, of its frame's origin
        (the free joint's own coordinates: no kinematics to run)."""
        return self._data.qpos[:3].tolist(), self._data.qvel[:3].tolist()

    def _pelvis_quaternion(self) -> tuple[float, float, float, float]:
        """The pelvis's orientation (x, y, z, w), from the free joint's (w, x, y, z)."""
        w, x, y, z = self._data.qpos[3:7]
        return float(x), float(y), float(z), float(w)

    def _engine_warning(self) -> str | None:
        """MuJoCo's word that the state is unstable: the :data:`INSTABILITY_WARNINGS` raised since
        reset (each a NaN, or a value beyond 1e10, in the accelerations, velocities or
        positions), e.g. ``"QACC unstable (mjWARN_BADQACC)"``, or None."""
        warning = self._data.warning
        raised = [(quantity, name) for quantity, name, index in INSTABILITY_WARNINGS if warning[index].number]
        if not raised:
            return None
        return f"{', '.join(q for q, _ in raised)} unstable ({', '.join(n for _, n in raised)})"

    def _whole_body_com(self) -> np.ndarray:
        return whole_body_com(self._model, self._data)

    def rgb_frame(self) -> np.ndarray:
        """(height, width, 3) uint8 frame from a camera following the centre of mass, by MuJoCo's
        renderer (headless: EGL or OSMesa, chosen by ``MUJOCO_GL``)."""
        if self._renderer is None:
            try:
                self._renderer = mujoco.Renderer(self._model, self.render_height, self.render_width)
            except Exception as e:  # no GL context: say what to install
                raise RuntimeError(f"MuJoCo cannot render here ({type(e).__name__}: {e}); install an OpenGL "
                                   "for headless use (Debian: libegl1 and set MUJOCO_GL=egl, or libosmesa6 and "
                                   "MUJOCO_GL=osmesa)") from None
        if getattr(self, "_heights_changed", False):  # this episode's rough patch, to this renderer's GPU context
            field = mujoco.mj_name2id(self._model, mujoco.mjtObj.mjOBJ_HFIELD, "rough")
            self._renderer._gl_context.make_current()
            mujoco.mjr_uploadHField(self._model, self._renderer._mjr_context, field)
            self._heights_changed = False
        camera = mujoco.MjvCamera()
        camera.lookat[:] = self._com
        camera.distance, camera.azimuth, camera.elevation = self.render_distance, 45.0 + 90.0, -20.0
        self._renderer.update_scene(self._data, camera)
        if self.render_markers:  # visual geoms of the scene, not of the model: the world is untouched
            from .render_markers import add_scene_markers

            add_scene_markers(self._renderer.scene, self.render_markers)
        return self._renderer.render().copy()
