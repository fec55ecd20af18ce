"""What runs and comparisons leave behind, as data: a run's result and a comparison's runs."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .results import read_jsonl

SESSIONS_FILE = "sessions.jsonl"
"""A run folder's record of where each stretch of the run was made (:func:`~optimizers.common.runner.record_session`)."""


@dataclass
class RunResult:
    """``result.json``: how one run ended."""

    label: str
    seed: int
    run_dir: Path
    status: str  # "done" or "failed"
    best_fitness: float = float("nan")
    best: dict[str, Any] | None = None
    sim_seconds_used: float = 0.0
    wall_seconds: float = 0.0
    generations: int = 0
    error: str | None = None
    """For a failed run: the one line that says why (the traceback is in failed.txt)."""

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["run_dir"] = str(self.run_dir)
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> RunResult:
        return cls(**{**d, "run_dir": Path(d["run_dir"])})


@dataclass
class Comparison:
    """Every run of a comparison, and the final evaluation of each finished one."""

    runs: list[RunResult]
    final: dict[str, dict[str, Any]]  # run folder name -> final evaluation
    out_dir: Path

    @property
    def failed(self) -> list[RunResult]:
        return [r for r in self.runs if r.status != "done"]


def read_sessions(path: Path) -> list[dict[str, Any]]:
    """A run's ``sessions.jsonl`` ([] when there is none); ValueError if a line is not a session's."""
    if not path.exists():
        return []
    sessions = read_jsonl(path)  # json's errors are ValueErrors
    for line in sessions:
        if not (isinstance(line, dict) and isinstance(line.get("from_sim_seconds"), (int, float))
                and isinstance(line.get("machine"), dict)):
            raise ValueError(f"{path}: not a session's line: {line!r}")
    return sessions
