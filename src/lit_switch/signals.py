"""SIGINT and SIGTERM unwind the stack, so every ``finally`` / ``except BaseException`` cleans up.

Python's default SIGTERM ends the process at once: an MLflow run stays RUNNING forever, a
generation's ``.partial-*`` folder stays behind. ``unwinding()`` makes both signals raise
``KeyboardInterrupt`` (``Terminated`` for SIGTERM) in the main thread instead, and remembers
which one came. Inside a fit Lightning catches the KeyboardInterrupt, marks the logger's run
FAILED and calls ``sys.exit(1)``; ``exit_code`` recognises that exit as the signal's.
``deferred()`` holds both signals back for a few statements that must not be cut in two
(registering a model version), delivering them right after. ``release_unwound()`` frees what an
interrupted store write still holds, before the run is marked FAILED; the write itself is rolled
back by ``registry.store.roll_back_interrupted_writes``.
"""

from __future__ import annotations

import gc
import signal
import threading
import traceback
from collections.abc import Iterator
from contextlib import contextmanager

SIGNALS = (signal.SIGINT, signal.SIGTERM)
RESUME_HINT = ("a run in progress is marked FAILED, nothing half-written is kept (no partial dataset, no "
               "half-registered version); rerun the command (`lit-switch pretrain ... resume=true` continues "
               "from the last checkpoint)")


class Terminated(KeyboardInterrupt):
    """Raised in the main thread on SIGTERM (a KeyboardInterrupt, so every Ctrl-C path handles it)."""


class Caught:
    """Which signal arrived while ``unwinding`` was active (None: none)."""

    def __init__(self) -> None:
        self.signum: int | None = None

    def exit_code(self, exc: BaseException) -> int | None:
        """128 + signal for an exit a signal caused (ours, or Lightning's ``sys.exit`` after it), else None."""
        if isinstance(exc, SystemExit) and self.signum is None:
            return None
        if isinstance(exc, (KeyboardInterrupt, SystemExit)):
            return 128 + int(self.signum or signal.SIGINT)
        return None

    def message(self) -> str:
        name = signal.Signals(self.signum or signal.SIGINT).name
        return f"interrupted by {name}: {RESUME_HINT}"


@contextmanager
def unwinding() -> Iterator[Caught]:
    """SIGINT / SIGTERM raise KeyboardInterrupt / Terminated while active; the old handlers come back after."""
    caught = Caught()
    if threading.current_thread() is not threading.main_thread():
        yield caught
        return

    def handler(signum, frame):
        caught.signum = signum
        raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()

    old = {s: signal.signal(s, handler) for s in SIGNALS}
    try:
        yield caught
    finally:
        for s, h in old.items():
            signal.signal(s, h)


@contextmanager
def deferred() -> Iterator[None]:
    """Hold SIGINT / SIGTERM back inside the block; one that came meanwhile is raised again on exit.

    The Python-level handlers are swapped (not the thread's signal mask: a process signal may
    land on any thread, and Python runs its handler in the main thread whatever the mask).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []
    old = {s: signal.signal(s, lambda signum, frame: pending.append(signum)) for s in SIGNALS}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        for s in dict.fromkeys(pending):
            signal.raise_signal(s)


def release_unwound(exc: BaseException) -> None:
    """Free what the frames ``exc`` (a KeyboardInterrupt / Terminated) unwound still hold; call it
    before writing to the store again (marking a run FAILED). Anything else: nothing is done.

    A signal that lands inside sqlite3's ``execute`` of one of MLflow's writes leaves that
    statement's cursor, with SQLite's write lock of the open transaction, referenced from the
    traceback's frames: KeyboardInterrupt is no ``Exception``, so MLflow's session does not roll
    back, and the connection, closed, lives on until its statement is freed. The FAILED mark that
    follows then waits out MLflow's 20 s busy timeout and fails "database is locked". Clearing the
    frames' locals (the traceback itself stays printable) and collecting frees the statement and
    the lock. The rollback of the cut connection (``registry.store._roll_back``) covers the
    deterministic case of tests/test_interrupted_write.py on its own, but not every timing:
    docs/notes/scripts/interrupted_writes.py measures each alone and both.
    """
    if isinstance(exc, KeyboardInterrupt):
        traceback.clear_frames(exc.__traceback__)
        gc.collect()
