"""Jobs N at a time, each in a child process of its own: how a comparison runs several runs at
once (``compare --concurrent-runs N``), so that runs which use one core each (SAC's, PPO's
during its gradient steps) do not leave the machine's other cores idle.

The children are started by forkserver where available, else spawn
(:func:`~optimizers.common.trials.evaluation.process_start_method`): never forked from a parent
that holds torch, threads or PyBullet clients. A job and its value travel as picklable data
between this tool's own processes, in memory; nothing is unpickled from a file.

Stopping: SIGTERM or SIGINT (a :class:`KeyboardInterrupt` in the parent, as the command line
raises for SIGTERM and SIGHUP too) is forwarded to every child as SIGTERM; each child's job
stops there as a run in one process does on SIGTERM (a :class:`KeyboardInterrupt` where it
is: its last checkpoint stands), the parent waits for every child to end, then raises the
interrupt again. A second interrupt while it waits kills the children that are left. A
child whose parent is gone, however it died (SIGKILL), stops itself so at once: no orphan goes
on holding its run folder.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any

from ..trials.evaluation import process_start_method

STOP_SIGNALS = frozenset({signal.SIGINT, signal.SIGTERM, signal.SIGHUP})
"""The signals that stop a command (the command line handles SIGTERM and SIGHUP as SIGINT)."""


@dataclass(frozen=True)
class Lost:
    """A job whose child ended without a value: ``reason``, one line (a job that raised, or a
    process that died, e.g. killed by the kernel for memory)."""

    reason: str


class Interrupted(KeyboardInterrupt):
    """A child's job was stopped by a signal sent to the child alone (not through the parent)."""


def check_concurrent_runs(value: Any, what: str = "concurrent_runs") -> int:
    """``value`` if it is an integer >= 1 (1: one run after another, in this process; N: N runs
    at once, each in a process of its own), else ValueError in one line naming the accepted values."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"{what} must be an integer >= 1 (1: one run at a time, in this process; N: N runs at "
                         f"once, each in a process of its own); got {value!r}")
    return value


def run_in_children(target: Callable[[Any], Any], jobs: Sequence[Any], at_once: int,
                    on_finished: Callable[[int], None] | None = None) -> list[Any]:
    """``target(job)`` for every job, ``at_once`` at a time, each in a new child process, started
    in the jobs' order; the values (or a :class:`Lost`) in the jobs' order. ``target`` must be
    a module-level function (the child imports it by name) and each job and value picklable.
    ``on_finished(i)`` is called in this process as job ``i`` ends. On an interrupt every child
    is stopped (the module's *Stopping*) and the interrupt is raised again, here."""
    check_concurrent_runs(at_once, "at_once")
    context = multiprocessing.get_context(process_start_method())
    values: list[Any] = [None] * len(jobs)
    waiting = list(range(len(jobs)))
    running: dict[int, tuple[Any, Connection]] = {}
    try:
        while waiting or running:
            while waiting and len(running) < at_once:
                i = waiting.pop(0)
                with _stop_signals_held():  # a stop while a child starts still finds it in `running`
                    receive, send = context.Pipe(duplex=False)
                    child = context.Process(target=_child, args=(target, jobs[i], send), name=f"job-{i}")
                    child.start()
                    running[i] = (child, receive)
                    send.close()
            ready = wait([receive for _, receive in running.values()])
            for i, (child, receive) in list(running.items()):
                if receive not in ready:
                    continue
                try:
                    kind, value = receive.recv()
                except EOFError:  # the child died before it could say anything
                    kind, value = "lost", None
                del running[i]  # before its pipe is closed: a stop from here on has nothing of it to wait for
                child.join()
                receive.close()
                if value is None and kind == "lost":
                    value = f"its process ended without a result ({_exit_reason(child.exitcode)})"
                if kind == "interrupted":
                    raise Interrupted(f"job {i} was stopped by a signal")
                values[i] = value if kind == "done" else Lost(value)
                if on_finished is not None:
                    on_finished(i)
    except KeyboardInterrupt:
        _stop(running)
        raise
    return values


def _stop(running: dict[int, tuple[Any, Connection]]) -> None:
    """SIGTERM to every child still running, then wait for all to end, reading (and dropping)
    what they still send, so that none blocks on a full pipe; a second interrupt: SIGKILL to
    those left, then wait."""
    for child, _ in running.values():
        _signal(child, signal.SIGTERM)
    left, killed = dict(running), False
    while left:
        try:
            ready = wait([receive for _, receive in left.values()])
            for i, (child, receive) in list(left.items()):
                if receive not in ready:
                    continue
                try:
                    receive.recv()  # a value sent before the stop: its run's files hold it
                except (EOFError, OSError):  # the child has ended
                    child.join()
                    receive.close()
                    del left[i]
        except KeyboardInterrupt:
            if not killed:
                killed = True
                for child, _ in left.values():
                    _signal(child, signal.SIGKILL)


def _signal(child: Any, signum: int) -> None:
    if child.pid is not None and child.exitcode is None:
        try:
            os.kill(child.pid, signum)
        except ProcessLookupError:
            pass


def _exit_reason(exitcode: int | None) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            return f"killed by {signal.Signals(-exitcode).name}"
        except ValueError:
            return f"killed by signal {-exitcode}"
    return f"exit code {exitcode}"


@contextmanager
def _stop_signals_held() -> Iterator[None]:
    """The stop signals held back inside the block (delivered as it ends)."""
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def _child(target: Callable[[Any], Any], job: Any, send: Connection) -> None:
    """A child's life: SIGTERM and SIGINT raise KeyboardInterrupt (once: a second signal, the
    parent's forward after a terminal's Ctrl-C reached both, is ignored), the job, its value
    sent; the parent watched meanwhile (gone, the child stops)."""

    def stop(signum: int, frame: Any) -> None:
        for sig in (signal.SIGTERM, signal.SIGINT):
            signal.signal(sig, signal.SIG_IGN)
        raise KeyboardInterrupt(signum)

    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, stop)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)  # a spawned child inherits the parent's mask
    threading.Thread(target=_stop_when_gone, daemon=True, name="parent-watchdog").start()
    try:
        message: tuple[str, Any] = ("done", target(job))
    except KeyboardInterrupt:
        message = ("interrupted", None)
    except BaseException as e:  # the job's own errors are its to report; this is what it did not catch
        message = ("lost", " ".join(f"{type(e).__name__}: {e}".split()))
    for sig in (signal.SIGTERM, signal.SIGINT):  # the job is over: a late stop must not cut its message
        signal.signal(sig, signal.SIG_IGN)
    try:
        send.send(message)
        send.close()
    except OSError:  # the parent is gone: nobody is waiting for the value (the run's files hold it)
        pass


def _stop_when_gone() -> None:
    """SIGTERM to this process once its parent is gone, the job then stopping as on the parent's
    forward. multiprocessing's parent sentinel (a pipe the parent holds open while it keeps this
    child's process object) ends the moment the parent dies, before anyone reaps it (a polled
    pid would still answer for a zombie)."""
    parent = multiprocessing.parent_process()
    if parent is None:
        return
    parent.join()
    os.kill(os.getpid(), signal.SIGTERM)
