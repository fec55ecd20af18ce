"""The gait library as one plain, versioned JSON file (issue 48, item 2).

Nothing in it runs code: it is read as a regular file within a size limit
(:func:`optimizers.common.storage.run_files.read_json`), every gait is a controller kind that is plain
data and open loop (``oscillator_graph`` by default), and each is checked to drive this body's
20 motors before it is used. Every problem is one line naming the file and what is wrong.

Layout (``format_version`` :data:`FORMAT_VERSION`)::

    {"format": "humanoid-crawl gait library", "format_version": 2,
     "env_kwargs": {...},            # the world the gaits were evolved in (engine among them)
     "body": {"actuation": "torque", "joint_strength": [...20 N·m], "joint_springs": null},
     "cycle_seconds": 1.0,           # every gait's period (integral frequencies on 1 Hz, §2.4)
     "optimizer": {"name": "ga", "options": {...}}, "seed": 0,
     "gaits": [{"command": "forwards", "kind": "oscillator_graph", "controller": {...},
                "evolved_from": ["standing"], "fitness": ..., "budget_sim_seconds": ...,
                "measured_after": "standing", "velocity_m_per_s": [forward, left], "yaw_rate_rad_per_s": ...,
                "energy_per_cycle": ..., "cycles": [{"forward": ..., "left": ..., "yaw": ...,
                "energy": ...}, ...]}, ...],
     "switching": [{"from": "forwards", "to": "turn_left", "progress_per_cycle": ...,
                    "steady_progress_per_cycle": ..., "retained": ...}, ...],
     "budget_sim_seconds": {"evolution": ..., "measurement": ...}}

``body`` (:func:`~humanoid_crawl_env.body_record.body_record`, as a ``best.json`` records it,
issue 49) is the body the gaits were evolved on, from ``env_kwargs``: a file whose body is not
the one its ``env_kwargs`` build here (a changed default, an edited file) is refused by name, and
so is following it on another body (:func:`~.following.follow_course` with ``--env-kw
joint_strength=10``), as ``humanoid-crawl replay`` refuses a ``best.json`` on another body.
Version-1 files (written before the body was recorded) still load; their body is taken to be
the one their ``env_kwargs`` build here, the only record they have.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from humanoid_crawl_env import NUM_MOTORS
from humanoid_crawl_env.body_record import body_mismatch, body_record
from humanoid_crawl_env.directed import DIRECTED_FITNESSES
from optimizers.common import OpenLoopController, OscillatorGraphController, RunFileError
from optimizers.common.storage.run_files import read_json

FORMAT = "humanoid-crawl gait library"
FORMAT_VERSION = 2
"""The version of the file's layout (2: the body is recorded); a reader refuses any but
:data:`READABLE_VERSIONS`, so a release that would not check the body refuses the file."""
READABLE_VERSIONS = (1, 2)
LIBRARY_KINDS: dict[str, type[OpenLoopController]] = {"oscillator_graph": OscillatorGraphController}
"""Controller kinds a library may hold: plain data, open loop (a function of time, so that a
switch on a cycle boundary keeps its phase). More kinds can be allowed as they are written."""
MAX_LIBRARY_BYTES = 16 * 1024 * 1024
"""The largest library file read: a ``best.json``'s limit (:data:`optimizers.common.storage.run_files.LIMITS`)."""


@dataclass
class Gait:
    """One gait of the library and what it was measured to do per cycle."""

    command: str
    """What it is for: one of :data:`~humanoid_crawl_env.directed.DIRECTED_FITNESSES`."""
    controller: OpenLoopController
    evolved_from: list[str]
    """``"standing"``, or the commands of the gaits whose states it was evolved from."""
    fitness: float
    """The best fitness its evolution found (the directed objective, m or rad per N·m·s)."""
    budget_sim_seconds: float
    """Simulated seconds its evolution spent."""
    cycles: list[dict[str, float]] = field(default_factory=list)
    """Each measured cycle: ``forward``, ``left`` (m), ``yaw`` (rad), ``energy`` (N·m·s)."""
    measured_after: str = "standing"
    """Where its cycles were measured: ``"standing"`` (after the 2 s start) or the command of the
    gait it was switched in from (:func:`~.evolution.measure_library`)."""

    @property
    def velocity_m_per_s(self) -> tuple[float, float]:
        """Mean (forward, left) velocity in the body's frame, m/s (one cycle is 1 s)."""
        if not self.cycles:
            return 0.0, 0.0
        return (float(np.mean([c["forward"] for c in self.cycles])), float(np.mean([c["left"] for c in self.cycles])))

    @property
    def yaw_rate_rad_per_s(self) -> float:
        return float(np.mean([c["yaw"] for c in self.cycles])) if self.cycles else 0.0

    @property
    def energy_per_cycle(self) -> float:
        return float(np.mean([c["energy"] for c in self.cycles])) if self.cycles else 0.0

    def to_dict(self) -> dict[str, Any]:
        return {"command": self.command, "kind": self.controller.kind, "controller": self.controller.to_dict(),
                "evolved_from": list(self.evolved_from), "fitness": self.fitness,
                "budget_sim_seconds": self.budget_sim_seconds, "velocity_m_per_s": list(self.velocity_m_per_s),
                "yaw_rate_rad_per_s": self.yaw_rate_rad_per_s, "energy_per_cycle": self.energy_per_cycle,
                "measured_after": self.measured_after, "cycles": [dict(c) for c in self.cycles]}


@dataclass
class GaitLibrary:
    """Gaits by command, the world they were evolved in, and what switching between them costs."""

    gaits: list[Gait]
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    cycle_seconds: float = 1.0
    optimizer: dict[str, Any] = field(default_factory=dict)
    seed: int = 0
    switching: list[dict[str, Any]] = field(default_factory=list)
    budget_sim_seconds: dict[str, float] = field(default_factory=dict)

    def gait(self, command: str) -> Gait:
        for g in self.gaits:
            if g.command == command:
                return g
        raise KeyError(f"the library has no {command!r} gait; it has {', '.join(self.commands)}")

    @property
    def commands(self) -> list[str]:
        return [g.command for g in self.gaits]

    @property
    def body(self) -> dict[str, Any]:
        """The body the gaits were evolved on (:func:`~humanoid_crawl_env.body_record.body_record`
        of :attr:`env_kwargs`)."""
        return body_record(self.env_kwargs)

    def check_body(self, env_kwargs: Mapping[str, Any]) -> None:
        """ValueError of one line naming what differs where ``env_kwargs``, laid over the
        library's own, build another body than its gaits were evolved on."""
        differs = body_mismatch(self.body, body_record({**self.env_kwargs, **env_kwargs}))
        if differs is not None:
            raise ValueError(f"env keywords {dict(env_kwargs)} change the body this library's gaits were evolved "
                             f"on: {differs}")

    def to_dict(self) -> dict[str, Any]:
        return {"format": FORMAT, "format_version": FORMAT_VERSION, "env_kwargs": dict(self.env_kwargs),
                "body": self.body,
                "cycle_seconds": self.cycle_seconds, "optimizer": dict(self.optimizer), "seed": self.seed,
                "gaits": [g.to_dict() for g in self.gaits], "switching": [dict(s) for s in self.switching],
                "budget_sim_seconds": dict(self.budget_sim_seconds)}

    @classmethod
    def from_dict(cls, doc: Any, where: str = "library") -> GaitLibrary:
        """A library from its JSON document, or ValueError of one line naming ``where`` and the problem."""
        if not isinstance(doc, dict) or doc.get("format") != FORMAT:
            raise ValueError(f"{where}: not a gait library (no \"format\": \"{FORMAT}\")")
        version = doc.get("format_version")
        if isinstance(version, bool) or version not in READABLE_VERSIONS:
            raise ValueError(f"{where}: gait library format_version {version!r}; this version "
                             f"reads {', '.join(map(str, READABLE_VERSIONS))}")
        gaits = doc.get("gaits")
        if not isinstance(gaits, list) or not gaits:
            raise ValueError(f"{where}: the library holds no gaits (\"gaits\" must be a non-empty list)")
        env_kwargs = doc.get("env_kwargs", {})
        if not isinstance(env_kwargs, dict):
            raise ValueError(f"{where}: \"env_kwargs\" must be an object")
        check_torque_body(env_kwargs, where)
        _check_recorded_body(doc, version, env_kwargs, where)
        cycle = doc.get("cycle_seconds", 1.0)
        if not (isinstance(cycle, (int, float)) and not isinstance(cycle, bool) and math.isfinite(cycle) and cycle > 0):
            raise ValueError(f"{where}: \"cycle_seconds\" must be a number > 0; got {cycle!r}")
        out = [gait_from_dict(g, f"{where}: gait {i}") for i, g in enumerate(gaits)]
        commands = [g.command for g in out]
        if len(set(commands)) != len(commands):
            raise ValueError(f"{where}: two gaits for one command ({', '.join(commands)})")
        return cls(out, dict(env_kwargs), float(cycle), dict(doc.get("optimizer") or {}), int(doc.get("seed", 0)),
                   list(doc.get("switching") or []), dict(doc.get("budget_sim_seconds") or {}))


def _check_recorded_body(doc: Mapping[str, Any], version: int, env_kwargs: Mapping[str, Any], where: str) -> None:
    """A version-2 file's ``body`` must be the one its ``env_kwargs`` build here (module docstring)."""
    if version < 2:
        return
    recorded = doc.get("body")
    if not isinstance(recorded, dict):
        raise ValueError(f"{where}: \"body\" must be an object (the body the gaits were evolved on, "
                         f"format_version 2); got {type(recorded).__name__}")
    try:
        here = body_record(env_kwargs)
    except ValueError as e:
        raise ValueError(f"{where}: \"env_kwargs\": {e}") from None
    differs = body_mismatch(recorded, here)
    if differs is not None:
        raise ValueError(f"{where} was evolved on another body than its env_kwargs build here: {differs}")


def gait_from_dict(doc: Any, where: str) -> Gait:
    """One gait from its JSON document (:meth:`Gait.to_dict`), or ValueError of one line naming
    ``where``: its command, a :data:`LIBRARY_KINDS` controller that drives this body's motors, its
    measured cycles."""
    if not isinstance(doc, dict):
        raise ValueError(f"{where} must be an object")
    command = doc.get("command")
    if command not in DIRECTED_FITNESSES:
        raise ValueError(f"{where}: command must be one of {', '.join(DIRECTED_FITNESSES)}; got {command!r}")
    kind = doc.get("kind")
    if kind not in LIBRARY_KINDS:
        raise ValueError(f"{where} ({command}): controller kind must be one of {', '.join(LIBRARY_KINDS)} (plain "
                         f"data, open loop); got {kind!r}")
    try:
        controller = LIBRARY_KINDS[kind].from_dict(doc.get("controller"))
        actions = np.asarray(controller.actions(np.zeros(1)))
    except (KeyError, TypeError, ValueError, AttributeError, IndexError) as e:
        raise ValueError(f"{where} ({command}): malformed {kind} controller: {e}") from None
    if actions.shape != (1, NUM_MOTORS):
        raise ValueError(f"{where} ({command}): its action has {actions.shape[-1] if actions.ndim else 0} entries, "
                         f"and this body has {NUM_MOTORS} motors")
    cycles = doc.get("cycles", [])
    if not isinstance(cycles, list) or not all(
            isinstance(c, dict) and all(isinstance(c.get(k), (int, float)) for k in ("forward", "left", "yaw", "energy"))
            for c in cycles):
        raise ValueError(f"{where} ({command}): \"cycles\" must be a list of {{forward, left, yaw, energy}} numbers")
    evolved_from = doc.get("evolved_from", [])
    if not isinstance(evolved_from, list) or not all(isinstance(x, str) for x in evolved_from):
        raise ValueError(f"{where} ({command}): \"evolved_from\" must be a list of strings")
    measured_after = doc.get("measured_after", "standing")
    if measured_after != "standing" and measured_after not in DIRECTED_FITNESSES:
        raise ValueError(f"{where} ({command}): \"measured_after\" must be \"standing\" or a command; "
                         f"got {measured_after!r}")
    return Gait(command, controller, evolved_from, float(doc.get("fitness", 0.0)),
                float(doc.get("budget_sim_seconds", 0.0)), [dict(c) for c in cycles], measured_after)


def save_library(library: GaitLibrary, path: str | Path) -> None:
    """Write ``library`` as JSON, atomically (the harness's writer: a temporary file in the same
    folder, synced and renamed over ``path``; the folder made if it is missing)."""
    import json

    from optimizers.common.storage.results import write_text

    write_text(Path(path), json.dumps(library.to_dict(), indent=1) + "\n")


def load_library(path: str | Path) -> GaitLibrary:
    """Read a library written by :func:`save_library`; ValueError of one line for any problem."""
    path = Path(path)
    try:
        doc = read_json(path, MAX_LIBRARY_BYTES, follow=True)
    except FileNotFoundError:
        raise ValueError(f"gait library not found: {path}") from None
    except RunFileError as e:
        raise ValueError(f"gait library {e}") from None
    return GaitLibrary.from_dict(doc, str(path))


def check_torque_body(env_kwargs: Mapping[str, Any], where: str = "env_kwargs") -> None:
    """ValueError of one line where ``env_kwargs`` ask for a body other than the torque motors:
    a library's gaits, its lead-ins and the steering controller drive the 20 motors, so MuJoCo's
    muscle body (``actuation="muscle"``, 46 excitations; issue 49) is refused before any trial
    runs. The directed objectives and ``HumanoidCrawlNavigate-v0`` themselves take the muscles."""
    actuation = env_kwargs.get("actuation", "torque")
    if actuation != "torque":
        raise ValueError(f"{where}: the gait library drives the {NUM_MOTORS} torque motors; actuation={actuation!r} "
                         "is not supported (evolve a muscle body's directed gait with humanoid-crawl run --fitness)")


def commands_of(names: Sequence[str] | str) -> list[str]:
    """Commands from a list or a comma-separated string, each checked (one line naming the accepted)."""
    items = [n.strip() for n in names.split(",")] if isinstance(names, str) else list(names)
    bad = [n for n in items if n not in DIRECTED_FITNESSES]
    if not items or bad or len(set(items)) != len(items):
        raise ValueError(f"commands must be distinct, from {', '.join(DIRECTED_FITNESSES)}; got {names!r}")
    return items
