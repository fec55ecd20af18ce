"""A library's evolution, checkpointed after every generation, so that an interrupted
``library evolve`` resumes exactly where it stopped.

The file lies beside the library (:func:`checkpoint_path`: ``library.json`` ->
``library.checkpoint.pkl``) and is removed once the library is written. It holds the gaits
evolved so far, the live state of the gait being evolved (its optimiser after its last ``tell``,
the simulated seconds it spent, its best gait so far), the wall seconds of every session before
this one and each session's start (machine and commit). With the same code, a resumed library
is the uninterrupted one bit for bit: the optimiser goes on from the very state it had, and
every trial is deterministic (the same on the process pool as serial). A session resumed by
other code goes on, as a run's does; its commit is in ``sessions``.

It is a pickle (an optimiser's whole state, as a run's ``checkpoint.pkl``), so it is signed
with this user's key (:mod:`optimizers.common.storage.signing`) and read back only if the
signature holds, or with ``trust`` (``--trust-checkpoint``: a checkpoint of your own from
another machine). It resumes only the library it was written for: a checkpoint of other
settings (commands, optimiser, options, budget, cycles, world, seed) is refused in one line,
before anything is evolved. The evaluator and its workers are not part of that: they change
no result.
"""

from __future__ import annotations

import json
import pickle
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from optimizers.common.storage.results import write_bytes
from optimizers.common.storage.run_files import exists, read_bytes
from optimizers.common.storage.signing import check_key, sign, verify

from .evolution import GaitSearch  # importable here too: the first library checkpoints pickled it by this module

if TYPE_CHECKING:
    from .evolution import LibrarySettings
    from .library_file import Gait

CHECKPOINT_VERSION = 1
"""The layout of the state a library checkpoint pickles; another version is refused by name."""
MAX_CHECKPOINT_BYTES = 256 * 1024 * 1024
"""The largest library checkpoint read (a GA's population of oscillator graphs is far smaller)."""


def checkpoint_path(library: Path) -> Path:
    """Where the checkpoint of the library written to ``library`` lies: beside it, ``NAME.checkpoint.pkl``."""
    return library.with_name(f"{library.stem}.checkpoint.pkl")


def settings_fingerprint(settings: LibrarySettings) -> str:
    """What a checkpoint must match to resume: every setting that changes the library (not the
    evaluator nor its workers), as canonical JSON. The optimiser's is its whole configuration as
    the library builds it (:func:`~.evolution.optimizer_config`: defaults, ``smoke``'s options and
    ``--option`` merged and typed), so ``weight_sigma=1`` and ``1.0``, or ``quick`` and ``30000``,
    are one library, and a default that changed between sessions is refused."""
    from optimizers.common.contract.plugin import recorded_config
    from optimizers.common.running.runner import jsonable

    from .evolution import optimizer_config

    _, config = optimizer_config(settings)
    doc = {"commands": list(settings.commands), "optimizer": settings.optimizer,
           "config": jsonable(recorded_config(config)), "budget_sim_seconds": settings.budget.sim_seconds,
           "gait_cycles": settings.gait_cycles, "lead_cycles": settings.lead_cycles,
           "measure_cycles": settings.measure_cycles, "switch_cycles": settings.switch_cycles,
           "env_kwargs": jsonable(dict(settings.env_kwargs)), "seed": settings.seed}
    return json.dumps(_numbers_as_floats(doc), sort_keys=True)


def _numbers_as_floats(x: Any) -> Any:
    """``x`` with every number a float (``1`` and ``1.0`` are one setting); booleans stay."""
    if isinstance(x, dict):
        return {k: _numbers_as_floats(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_numbers_as_floats(v) for v in x]
    return float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else x


@dataclass
class LibraryCheckpoint:
    """A library's evolution so far, and the file it is kept in (module docstring); the
    :class:`~.evolution.EvolutionState` that :func:`~.evolution.evolve_library` goes on from."""

    path: Path
    fingerprint: str
    gaits: list[Gait] = field(default_factory=list)
    """The gaits evolved so far, in command order."""
    search: GaitSearch | None = None
    """The next gait's evolution, if it has begun."""
    wall_seconds: float = 0.0
    """Wall seconds of evolution, every session's up to its last save (a session's time after
    its last generation is lost with it, so after an interruption this is a lower bound)."""
    sessions: list[dict[str, Any]] = field(default_factory=list)
    """Each start of this library's evolution: when, from which gait and generation, the commit and the machine."""

    @classmethod
    def open(cls, path: Path, settings: LibrarySettings, trust: bool = False) -> LibraryCheckpoint:
        """The checkpoint at ``path`` if there is one (signed, of these very settings), else an
        empty one; this start is added to its sessions (and, when it resumes, kept in the file at
        once, so that a session stopped before its first generation is still recorded)."""
        from optimizers.common.storage.provenance import session_record

        check_key()  # a broken key refuses the evolution before any work, not at its first save
        checkpoint = cls(path, settings_fingerprint(settings))
        if exists(path):
            checkpoint._load(trust)
        generation = checkpoint.search.optimizer.generation if checkpoint.search is not None else 0
        checkpoint.sessions.append(session_record(len(checkpoint.sessions) + 1, from_gait=len(checkpoint.gaits),
                                                  from_generation=generation))
        if checkpoint.resumed:
            checkpoint.save(checkpoint.gaits, checkpoint.search, checkpoint.wall_seconds)
        return checkpoint

    @property
    def resumed(self) -> bool:
        """Whether it goes on from an earlier session's state."""
        return bool(self.gaits) or self.search is not None

    def _load(self, trust: bool) -> None:
        anew = "delete it to start the library anew"
        data = verify(read_bytes(self.path, MAX_CHECKPOINT_BYTES), f"library checkpoint {self.path}", trust,
                      restart="start the library anew")  # before anything is unpickled
        try:
            state = pickle.loads(data)  # signed by this user's key (or trusted): see the module docstring
        except Exception as e:  # a truncated file, or classes that moved: one line
            raise ValueError(f"library checkpoint {self.path} is corrupt or from another version "
                             f"({type(e).__name__}); {anew}") from None
        if not isinstance(state, dict) or state.get("version") != CHECKPOINT_VERSION:
            raise ValueError(f"library checkpoint {self.path} is from another version; {anew}")
        if state.get("settings") != self.fingerprint:
            raise ValueError(f"library checkpoint {self.path} is of another library (other commands, optimiser "
                             f"settings, budget, cycles, world or seed, or defaults that changed since it was "
                             f"written); rerun its own command, or delete it to start this one anew")
        try:
            self.gaits, self.search = list(state["gaits"]), state["search"]
            self.wall_seconds, self.sessions = float(state["wall_seconds"]), list(state["sessions"])
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"library checkpoint {self.path} is corrupt ({type(e).__name__}); {anew}") from None

    def save(self, gaits: list[Gait], search: GaitSearch | None, wall_seconds: float) -> None:
        """Keep this state in the file, atomically (a kill leaves the last whole one)."""
        self.gaits, self.search, self.wall_seconds = list(gaits), search, wall_seconds
        state = {"version": CHECKPOINT_VERSION, "settings": self.fingerprint, "gaits": self.gaits,
                 "search": search, "wall_seconds": wall_seconds, "sessions": self.sessions}
        write_bytes(self.path, sign(pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)))

    def remove(self) -> None:
        """Delete the file (the library it was for is written)."""
        self.path.unlink(missing_ok=True)
