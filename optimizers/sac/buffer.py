"""The replay buffer's size: the transitions a run can store, the memory they take, and the check
that refuses a buffer the machine cannot hold before a byte of it is allocated."""

from __future__ import annotations

import math
import os

import numpy as np
from gymnasium import spaces

CHECKPOINT_COPIES = 4
"""Copies of the buffer's filled part that checkpoints hold besides the buffer itself, at most:
while one is saved, its ``.npz`` bytes, the harness's plain archive of the checkpoint
(optimizers.common.storage.plain_state) and its signed copy
(optimizers.common.storage.signing); in a resumed run, one more, the state of the checkpoint it started
from, which the harness keeps (resuming itself holds no more: the file's content, its state, the
arrays read from it)."""


def capacity(buffer_size: int, budget_steps: int, n_envs: int) -> int:
    """The transitions the buffer is allocated for: ``buffer_size``, or fewer when the budget
    cannot pay for more steps (``budget_steps`` control steps of all environments together),
    rounded up to whole vector steps. A buffer that never fills samples like a larger one (SB3
    samples below its write position), so the numbers are those of ``buffer_size``."""
    steps = math.ceil(budget_steps / n_envs) * n_envs
    return max(min(buffer_size, steps), n_envs)


def transition_bytes(observation_space: spaces.Box, action_space: spaces.Box) -> int:
    """Bytes one transition takes in SB3's ``ReplayBuffer`` (``optimize_memory_usage=False``):
    the observation and the next one in the observation space's dtype, the action in the action
    space's (float32), and the reward, done and timeout flags, float32 each."""
    obs = math.prod(observation_space.shape) * np.dtype(observation_space.dtype).itemsize
    action_dtype = np.float32 if action_space.dtype == np.float64 else action_space.dtype  # SB3's _maybe_cast_dtype
    action = math.prod(action_space.shape) * np.dtype(action_dtype).itemsize
    return 2 * obs + action + 3 * 4


def available_memory_bytes() -> int | None:
    """Bytes of memory the system can give without swapping (Linux's ``MemAvailable``), or the
    free physical pages elsewhere; None when neither can be read."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def _size(n: float) -> str:
    for unit in ("bytes", "KB", "MB", "GB", "TB", "PB"):
        if n < 1000 or unit == "PB":
            return f"{n:,.0f} {unit}" if unit == "bytes" else f"{n:,.1f} {unit}"
        n /= 1000
    raise AssertionError("unreachable")


def check_memory(transitions: int, per_transition: int, buffer_size: int, available: int | None) -> None:
    """Refuse (ValueError, one line) a buffer of ``transitions`` whose bytes, with the copies
    checkpoints hold of it (:data:`CHECKPOINT_COPIES`), exceed ``available``; None: no limit known."""
    needed = transitions * per_transition * (1 + CHECKPOINT_COPIES)
    if available is not None and needed > available:
        raise ValueError(
            f"buffer_size={buffer_size} needs {_size(needed)} of memory ({transitions:,} transitions of "
            f"{per_transition} bytes, and the {CHECKPOINT_COPIES} copies checkpoints hold), but "
            f"{_size(available)} is available: lower buffer_size to at most "
            f"{available // (per_transition * (1 + CHECKPOINT_COPIES)):,}")


CHECKPOINT_MARGIN = 64 * 2**20
"""Bytes a checkpoint holds besides the buffer, at most counted: networks, Adam's moments, the
environments' journals, the best's files (a few MB at rl-zoo3's 256 x 256)."""


def check_checkpoint_size(transitions: int, per_transition: int, buffer_size: int, limit: int) -> None:
    """Refuse (ValueError, one line) a buffer of ``transitions`` whose checkpoint could exceed
    ``limit`` bytes, the most a checkpoint is read (``checkpoint.npz``'s): a run must not write a
    checkpoint it cannot resume from."""
    if transitions * per_transition + CHECKPOINT_MARGIN > limit:
        raise ValueError(
            f"buffer_size={buffer_size} makes a checkpoint of {_size(transitions * per_transition)} "
            f"({transitions:,} transitions of {per_transition} bytes), over the {_size(limit)} a checkpoint is "
            f"read back: lower buffer_size to at most {(limit - CHECKPOINT_MARGIN) // per_transition:,}")
