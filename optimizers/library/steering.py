"""The steering controller: a gait library driven by waypoints or commands (issue 48, item 3).

The paper's §1 layer, closed at the gait level: on every cycle boundary the controller reads the
body's measured heading and position from the observation, chooses the library gait that the
command calls for, and plays it for the cycle (optionally blending from the previous gait over the
cycle). It is a controller kind of its own, ``steering``: plain data (the gaits as
``oscillator_graph`` data, the plan, the rule's parameters), so a ``best.json``-style file of it
replays in a fresh process under the trust rules, running no code.

**What it measures.** The heading is the pelvis's (:func:`humanoid_crawl_env.directed.pelvis_heading`,
from the observation's quaternion), unwrapped step by step and averaged over the cycle just
ended, as the directed objectives average it (their ``heading_window``): a gait swings the pelvis
within its cycle, and the rule should steer by where the gait goes, not by the phase of the
swing. The position is, on ``HumanoidCrawlNavigate-v0`` without
waypoints of its own, the env's target in the body's frame (the observation's last two entries:
exact); otherwise (waypoints of its own, on either env) dead reckoning: the pelvis's velocity in
the observation integrated over each control step from the origin, an estimate that drifts by the
pelvis's sway about the centre of mass (decimetres over a course).

**The rule, each cycle** (from ``start_seconds``, 2 s, §2.4; before it the library's first gait, the
one evolved from the standing start, plays):

* *waypoints*: the bearing of the target in the body's frame. Within the dead band, forwards;
  behind (beyond 180 degrees less the dead band) and with a ``backwards`` gait, backwards; else the
  turn towards it. A waypoint is reached within ``reach_radius`` (its env's, 0.5 m); after the last
  the body is let go (zero action).
* *commands*, a stream of ``(seconds, speed m/s, yaw rate rad/s)``: the commanded heading is the
  yaw rate integrated from the heading at ``start_seconds``; outside the dead band of it, the turn
  towards it; else forwards for a positive speed, backwards for a negative one, and for zero the
  gait of the smallest measured speed. After the stream, zero action.

The dead band is ``deadband_degrees`` (20) or half the turn gait's measured yaw per cycle, the
larger: a turn cycle that turns 60 degrees would overshoot a bearing of less than 30, so the rule
goes straight there instead of oscillating between the turns.

**The lookahead rule** (``rule="lookahead"``, for waypoints and the navigation env's target; a
command stream is followed by the rule above) chooses by what the gaits were measured to do, not
by their names: each gait's mean displacement per cycle in the body's frame (``forward``,
``left``) and its yaw per cycle, from the library, are composed over every sequence of
``horizon_cycles`` gaits (3 by default: a turn of 90 degrees at 30 to 60 degrees a cycle, then a
step towards the target, fits in it), and the first gait of the sequence whose path comes nearest
the target (its least distance over the horizon; ties to the earlier, then to the library's
order) is played. So a gait that drifts or turns while it walks is steered by its drift, and one
that does not do its command is used for what it does. The paper has no steering rule; the
bearing rule stays the default, since the campaign of issue 48 (``experiments/steer-vs-rl``) was
stated with it. The sequences' paths are fixed by the library, so they are composed once, when
the controller is made, and a choice costs one array operation.

**One cycle of each gait** is sampled at the control rate once and played from that table, so every
gait repeats exactly and a step costs one table look-up, whatever the gait's size.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from humanoid_crawl_env import NUM_MOTORS
from humanoid_crawl_env.action_layout import TORQUE_LAYOUT, ActionLayout
from humanoid_crawl_env.body_env import CONTACT_GROUPS, OBS_SIZE
from humanoid_crawl_env.course import DEFAULT_REACH_RADIUS, check_course
from humanoid_crawl_env.directed import pelvis_heading, wrap_angle
from optimizers.common import JsonController

from .cycles import CYCLE_SECONDS
from .library_file import GaitLibrary, gait_from_dict

DEFAULT_DEADBAND_DEGREES = 20.0
"""degrees, the least bearing (or heading error) the rule turns for. The paper has no steering
rule; a bang-bang heading rule with a dead band is the simplest that closes the loop. 20 degrees
keeps the body within 0.5 m (the reach radius) of a waypoint 1.5 m ahead, the shortest leg of a
drawn course."""
START_SECONDS = 2.0
"""s, the first cycle the rule chooses at: the start time after the start-up fall (§2.4)."""
MAX_COMMAND_SECONDS = 3600.0
"""s, the longest command stream accepted (an hour of commands; a longer one is a typo)."""
RULES = ("bearing", "lookahead")
"""How a target's gait is chosen (module docstring): by its bearing and the gaits' names, or by
the gaits' measured cycles over a short horizon."""
DEFAULT_HORIZON_CYCLES = 3
"""Cycles the lookahead rule plans over (module docstring: a 90 degree turn and a step fit)."""
MAX_HORIZON_CYCLES = 6
"""The longest horizon accepted: 4 gaits make 4^6 = 4,096 sequences, a library of every directed
command's gait (6) 6^6 = 46,656 (4.5 MB of paths, composed once)."""


class SteeringController(JsonController):
    """A gait library steered by waypoints or a command stream (module docstring).

    ``gaits`` maps commands to (controller document, measured yaw per cycle in rad, measured
    forward speed in m/s), in library order; give ``waypoints`` ((n, 2) m) or ``commands`` (rows
    of seconds, m/s, rad/s), or neither to follow ``HumanoidCrawlNavigate-v0``'s target;
    ``rule`` and ``horizon_cycles`` choose how a target's gait is chosen (:data:`RULES`)."""

    kind = "steering"

    def __init__(self, gaits: Sequence[Mapping[str, Any]], waypoints: Sequence[Sequence[float]] | None = None,
                 commands: Sequence[Sequence[float]] | None = None, reach_radius: float = DEFAULT_REACH_RADIUS,
                 deadband_degrees: float = DEFAULT_DEADBAND_DEGREES, blend: bool = False, control_hz: int = 60,
                 rule: str = "bearing", horizon_cycles: int = DEFAULT_HORIZON_CYCLES) -> None:
        if not isinstance(gaits, (list, tuple)) or not gaits:
            raise ValueError("a steering controller needs a library of at least one gait; got none")
        self._gaits = [gait_from_dict(g, f"steering gait {i}") for i, g in enumerate(gaits)]
        self._documents = [dict(g) for g in gaits]
        self.commands_by_gait = [g.command for g in self._gaits]
        if len(set(self.commands_by_gait)) != len(self.commands_by_gait):
            raise ValueError(f"steering gaits: two for one command ({', '.join(self.commands_by_gait)})")
        if waypoints is not None and commands is not None:
            raise ValueError("give a steering controller waypoints or commands, not both")
        self.waypoints = None if waypoints is None else check_course(waypoints)
        self.commands = None if commands is None else _check_commands(commands)
        for name, value, lo, hi in (("reach_radius", reach_radius, 0.0, 5.0),
                                    ("deadband_degrees", deadband_degrees, 0.0, 90.0)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not lo < value <= hi:
                raise ValueError(f"{name} must be a number in ({lo:g}, {hi:g}]; got {value!r}")
        if not isinstance(blend, bool):
            raise ValueError(f"blend must be true or false; got {blend!r}")
        if isinstance(control_hz, bool) or not isinstance(control_hz, int) or not 10 <= control_hz <= 2400:
            raise ValueError(f"control_hz must be an integer in 10..2400; got {control_hz!r}")
        if rule not in RULES:
            raise ValueError(f"rule must be one of {', '.join(RULES)}; got {rule!r}")
        if isinstance(horizon_cycles, bool) or not isinstance(horizon_cycles, int) \
                or not 1 <= horizon_cycles <= MAX_HORIZON_CYCLES:
            raise ValueError(f"horizon_cycles must be an integer in 1..{MAX_HORIZON_CYCLES}; got {horizon_cycles!r}")
        self.rule, self.horizon_cycles = rule, horizon_cycles
        self.reach_radius, self.blend, self.control_hz = float(reach_radius), blend, control_hz
        self.deadband_degrees = float(deadband_degrees)
        self._per_cycle = int(round(CYCLE_SECONDS * control_hz))
        phases = np.arange(self._per_cycle) / control_hz
        self._tables = {g.command: np.clip(np.asarray(g.controller.actions(phases), dtype=np.float64), -1.0, 1.0)
                        for g in self._gaits}
        yaw = {g.command: abs(g.yaw_rate_rad_per_s) * CYCLE_SECONDS for g in self._gaits}
        turns = [yaw[c] for c in ("turn_left", "turn_right") if c in yaw]
        self.deadband = max(math.radians(self.deadband_degrees), 0.5 * max(turns, default=0.0))
        """rad, the dead band the rule uses (module docstring)."""
        self._speeds = {g.command: math.hypot(*g.velocity_m_per_s) for g in self._gaits}
        self._first_gaits, self._paths = _sequence_paths(self._gaits, horizon_cycles) if rule == "lookahead" \
            else (np.zeros(0, dtype=int), np.zeros((0, 0, 2)))
        self._reset(None)

    @property
    def layout(self) -> ActionLayout:
        """What this controller's outputs drive: the 20 torque motors (every library gait is checked
        to drive them, :func:`~.library_file.gait_from_dict`), so that a ``best.json`` of it made
        for another body (the MuJoCo muscles' 46 excitations) is refused by name when it is saved
        or loaded (:func:`optimizers.common.graphs.controller_files.check_body`), not at its first step."""
        return TORQUE_LAYOUT

    @classmethod
    def from_library(cls, library: GaitLibrary, **kwargs: Any) -> SteeringController:
        """A steering controller of ``library``'s gaits; ``kwargs`` as the constructor's."""
        return cls([g.to_dict() for g in library.gaits], control_hz=int(kwargs.pop("control_hz", 60)), **kwargs)

    # -- the loop ------------------------------------------------------------------------------

    def _reset(self, observation: np.ndarray | None) -> None:
        self.current = self.commands_by_gait[0]
        """The gait playing (a command), or None once the plan is done."""
        self.previous: str | None = None
        self.switches: list[tuple[float, str | None]] = [(0.0, self.current)]
        """(time s, gait) at each choice that changed the gait, from the start."""
        self._x = self._y = 0.0
        """m, the dead-reckoned position of the pelvis (from the origin, where the body stands)."""
        self._reached = 0
        self._command_heading: float | None = None
        self._step = 0
        self._last_heading: float | None = None
        self._unwrapped = self._cycle_sum = 0.0
        self._cycle_steps = 0

    def act(self, observation: np.ndarray, time: float) -> np.ndarray:
        """The action at ``time`` (s, a control step of ``control_hz``) after ``observation``; the
        first call of an episode is at time 0, which starts the plan afresh."""
        step = int(round(time * self.control_hz))
        if step == 0:
            self._reset(observation)
        elif step != self._step + 1:
            raise ValueError(f"a steering controller is stepped in order, one control step of 1/{self.control_hz} s "
                             f"at a time; got t = {time:g} s after step {self._step}")
        else:  # dead reckoning, in floats: the step's cost is a few look-ups
            self._x += float(observation[44]) / self.control_hz
            self._y += float(observation[45]) / self.control_hz
        self._step = step
        heading = pelvis_heading((float(observation[40]), float(observation[41]), float(observation[42]),
                                  float(observation[43])))
        self._unwrapped = heading if self._last_heading is None else \
            self._unwrapped + wrap_angle(heading - self._last_heading)
        self._last_heading = heading
        self._cycle_sum += self._unwrapped
        self._cycle_steps += 1
        phase = step % self._per_cycle
        if phase == 0:
            if time >= START_SECONDS - 1e-9:
                mean = wrap_angle(self._cycle_sum / self._cycle_steps)  # the cycle just ended
                choice = self._choose(observation, time, mean, heading)
                if choice != self.current:
                    self.previous, self.current = self.current, choice
                    self.switches.append((time, choice))
                else:
                    self.previous = None
            self._cycle_sum, self._cycle_steps = 0.0, 0
        if self.current is None:
            return np.zeros(NUM_MOTORS)
        action = self._tables[self.current][phase].copy()  # the table stays the gait's
        if self.blend and self.previous is not None:
            weight = phase / self._per_cycle
            action = (1.0 - weight) * self._tables[self.previous][phase] + weight * action
        return action

    def _choose(self, observation: np.ndarray, time: float, heading: float, now: float) -> str | None:
        """The gait for the next cycle, steering by the cycle's mean ``heading`` (rad); ``now`` is
        the instant's, whose frame the navigation env's target is given in."""
        if self.commands is not None:
            return self._follow_commands(heading, time)
        target = self._target(observation, heading)
        if target is None:
            return None
        bearing = math.atan2(target[1], target[0])
        if self.waypoints is None:  # the env's target is in the instant's frame: turn it into the cycle's
            bearing = wrap_angle(bearing + now - heading)
        if self.rule == "lookahead":
            distance = math.hypot(target[0], target[1])
            return self.choose_for_target((distance * math.cos(bearing), distance * math.sin(bearing)))
        return self.choose_for_bearing(bearing)

    def _target(self, observation: np.ndarray, heading: float) -> tuple[float, float] | None:
        """The target in the body's frame (m), or None when the plan is done."""
        if self.waypoints is None:  # the navigation env's own target (its last two entries)
            if len(observation) not in (OBS_SIZE + 2, OBS_SIZE + len(CONTACT_GROUPS) + 2):
                raise ValueError(f"a steering controller without waypoints or commands follows "
                                 f"HumanoidCrawlNavigate-v0's target, whose observation has {OBS_SIZE + 2} entries "
                                 f"(or {OBS_SIZE + len(CONTACT_GROUPS) + 2}); got {len(observation)}")
            forward, left = float(observation[-2]), float(observation[-1])
            return None if forward == 0.0 and left == 0.0 else (forward, left)
        while self._reached < len(self.waypoints):
            dx, dy = float(self.waypoints[self._reached][0]) - self._x, float(self.waypoints[self._reached][1]) - self._y
            if math.hypot(dx, dy) > self.reach_radius:
                c, s = math.cos(heading), math.sin(heading)
                return c * dx + s * dy, -s * dx + c * dy
            self._reached += 1
        return None

    def choose_for_bearing(self, bearing: float) -> str:
        """The gait for a target at ``bearing`` (rad in the body's frame, left positive): the rule above."""
        have = set(self.commands_by_gait)
        if abs(bearing) <= self.deadband and "forwards" in have:
            return "forwards"
        if abs(bearing) >= math.pi - self.deadband and "backwards" in have:
            return "backwards"
        turn = "turn_left" if bearing > 0 else "turn_right"
        if turn in have:
            return turn
        return "forwards" if "forwards" in have else self.commands_by_gait[0]

    def choose_for_target(self, target: tuple[float, float]) -> str:
        """The lookahead rule's gait for a target at ``target`` (m, forward and left in the body's
        frame): the first of the sequence whose measured path comes nearest it (module docstring)."""
        gaps = np.hypot(self._paths[:, :, 0] - target[0], self._paths[:, :, 1] - target[1])  # (sequences, cycles)
        # the nearest approach; ties to the one that gets there first, then to the sequences' order (a stable sort)
        chosen = np.lexsort((gaps.argmin(axis=1), gaps.min(axis=1)))[0]
        return self.commands_by_gait[int(self._first_gaits[chosen])]

    def _follow_commands(self, heading: float, time: float) -> str | None:
        assert self.commands is not None
        if self._command_heading is None:
            self._command_heading = heading
        elapsed = time - START_SECONDS
        ends = np.cumsum(self.commands[:, 0])
        index = int(np.searchsorted(ends, elapsed, side="right"))
        if index >= len(self.commands):
            return None
        # the commanded heading: the yaw rates integrated over the stream up to now
        starts = ends - self.commands[:, 0]
        spans = np.clip(elapsed - starts, 0.0, self.commands[:, 0])
        wanted = self._command_heading + float((spans * self.commands[:, 2]).sum())
        row = self.commands[index]
        error = wrap_angle(wanted - heading)
        return self._for_error(error, float(row[1]))

    def _for_error(self, error: float, speed: float) -> str:
        have = set(self.commands_by_gait)
        if abs(error) > self.deadband:
            turn = "turn_left" if error > 0 else "turn_right"
            if turn in have:
                return turn
        if speed > 0 and "forwards" in have:
            return "forwards"
        if speed < 0 and "backwards" in have:
            return "backwards"
        return min(self.commands_by_gait, key=lambda c: self._speeds[c])

    # -- plain data ----------------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        return {"gaits": [dict(g) for g in self._documents],
                "waypoints": None if self.waypoints is None else self.waypoints.tolist(),
                "commands": None if self.commands is None else self.commands.tolist(),
                "reach_radius": self.reach_radius, "deadband_degrees": self.deadband_degrees, "blend": self.blend,
                "control_hz": self.control_hz, "rule": self.rule, "horizon_cycles": self.horizon_cycles}

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> SteeringController:
        if not isinstance(d, Mapping):
            raise ValueError(f"a steering controller is an object; got {type(d).__name__}")
        unknown = sorted(set(d) - {"gaits", "waypoints", "commands", "reach_radius", "deadband_degrees", "blend",
                                   "control_hz", "rule", "horizon_cycles"})
        if unknown:
            raise ValueError(f"unknown steering controller field(s) {unknown}")
        return cls(d.get("gaits"), d.get("waypoints"), d.get("commands"), d.get("reach_radius", DEFAULT_REACH_RADIUS),
                   d.get("deadband_degrees", DEFAULT_DEADBAND_DEGREES), d.get("blend", False), d.get("control_hz", 60),
                   d.get("rule", "bearing"), d.get("horizon_cycles", DEFAULT_HORIZON_CYCLES))


def _sequence_paths(gaits: Sequence[Any], horizon: int) -> tuple[np.ndarray, np.ndarray]:
    """Every sequence of ``horizon`` gaits, as the index of its first gait and its path: the body's
    position (m, in its frame at the sequence's start) after each cycle, each gait moving it by its
    measured mean displacement per cycle in its own frame at the cycle's start and turning it by
    its measured yaw per cycle. Shapes (sequences,) and (sequences, horizon, 2); sequences in
    lexicographic order of the gaits' library order."""
    for g in gaits:  # the rule steers by these numbers: without them it would play the first gait, always
        numbers = [v for c in g.cycles for v in (c.get("forward"), c.get("left"), c.get("yaw"))]
        if not g.cycles or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in numbers):
            raise ValueError(f"the lookahead rule steers by each gait's measured cycles; gait {g.command!r} has "
                             f"{'none' if not g.cycles else 'a non-finite or missing forward, left or yaw'} "
                             f"(measure the library, or use rule='bearing')")
    step = np.array([[g.velocity_m_per_s[0] * CYCLE_SECONDS, g.velocity_m_per_s[1] * CYCLE_SECONDS,
                      g.yaw_rate_rad_per_s * CYCLE_SECONDS] for g in gaits])
    sequences = np.array(np.meshgrid(*[np.arange(len(gaits))] * horizon, indexing="ij")).reshape(horizon, -1).T
    x = np.zeros(len(sequences))
    y = np.zeros(len(sequences))
    heading = np.zeros(len(sequences))
    paths = np.zeros((len(sequences), horizon, 2))
    for k in range(horizon):
        forward, left, yaw = step[sequences[:, k]].T
        c, s = np.cos(heading), np.sin(heading)
        x, y, heading = x + c * forward - s * left, y + s * forward + c * left, heading + yaw
        paths[:, k, 0], paths[:, k, 1] = x, y
    return sequences[:, 0], paths


def _check_commands(commands: Any) -> np.ndarray:
    """Rows of (seconds > 0, speed m/s, yaw rate rad/s), finite, at most an hour in all."""
    accepted = "a list of [seconds > 0, speed m/s, yaw rate rad/s] rows"
    if not isinstance(commands, (list, tuple, np.ndarray)) or len(commands) == 0 or not all(
            isinstance(r, (list, tuple, np.ndarray)) and len(r) == 3
            and all(not isinstance(v, bool) and isinstance(v, (int, float, np.integer, np.floating)) for v in r)
            for r in commands):
        raise ValueError(f"commands must be {accepted}; got {commands!r}")
    rows = np.asarray(commands, dtype=np.float64)
    if not np.isfinite(rows).all() or (rows[:, 0] <= 0).any():
        raise ValueError(f"commands must be {accepted}, finite; got {commands!r}")
    if rows[:, 0].sum() > MAX_COMMAND_SECONDS:
        raise ValueError(f"commands must last at most {MAX_COMMAND_SECONDS:g} s in all; got {rows[:, 0].sum():g} s")
    return rows
