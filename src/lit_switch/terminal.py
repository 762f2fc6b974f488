"""A clean terminal by default: library start-up chatter off unless ``--verbose``.

Off by default (``LIT_SWITCH_VERBOSE`` unset or 0, inherited by env worker processes):
Lightning's INFO lines (accelerator, TPU, tips, "max_steps reached"), MLflow's and alembic's
INFO lines (database migrations, "Registered model ... already exists"), and the
gymnasium-robotics import notice about Adroit envs we never use. Warnings and errors still
show. Our own progress bars and one-line summaries are unaffected.
"""

from __future__ import annotations

import logging
import os

ENV = "LIT_SWITCH_VERBOSE"
# Lightning resets its package loggers to INFO when imported: the children, set explicitly, win
QUIET_LOGGERS = ("lightning", "lightning.pytorch", "lightning.fabric", "pytorch_lightning", "mlflow", "alembic",
                 "pytorch_lightning.utilities.rank_zero", "lightning.pytorch.utilities.rank_zero",
                 "lightning.fabric.utilities.rank_zero", "lightning.pytorch.accelerators.cuda",
                 "lightning.fabric.utilities.seed", "alembic.runtime.migration")


def verbose() -> bool:
    return os.environ.get(ENV, "0") == "1"


def configure(is_verbose: bool) -> None:
    """Set the verbosity of this process and of every process it starts."""
    os.environ[ENV] = "1" if is_verbose else "0"
    if is_verbose:
        return
    for name in QUIET_LOGGERS:
        logging.getLogger(name).setLevel(logging.WARNING)
    # its ERROR traceback of a locked / read-only SQLite store: the CLI's one line says it (faults.py)
    logging.getLogger("mlflow.store.db.utils").setLevel(logging.CRITICAL)
    silence_notices()
    try:  # MLflow prints this one with its own eprint, outside logging
        import mlflow.tracking._model_registry.fluent as fluent

        fluent.eprint = lambda *a, **k: None
    except (ImportError, AttributeError):
        pass


def silence_notices() -> None:
    """Drop the Farama notice gymnasium-robotics prints at import (call before importing it)."""
    if verbose():
        return
    try:
        import farama_notifications

        farama_notifications.notifications.pop("gymnasium_robotics", None)
    except ImportError:
        pass


class LineBar:
    """A progress bar for a stream that is not a terminal (a file, CI, ``nohup``): instead of
    tqdm's carriage-return redraws, one line ``DESC: k/N (P%), E elapsed, ETA M`` at most each
    ``every`` share of the total and at least ``min_s`` apart, and one at the end. The calls
    the project makes of tqdm: ``update``, ``set_postfix_str``, ``close``."""

    def __init__(self, total: float, desc: str, unit: str = "it", stream=None, every: float = 0.1,
                 min_s: float = 30.0, clock=None):
        import sys
        import time

        self.total, self.desc, self.unit = float(total or 0), desc, unit
        self.stream, self.every, self.min_s = stream or sys.stderr, float(every), float(min_s)
        self.clock = clock or time.monotonic
        self.t0 = self.last_t = self.clock()
        self.n, self.next, self.postfix, self.closed = 0.0, float(every), "", False

    def _line(self) -> str:
        el = self.clock() - self.t0
        share = self.n / self.total if self.total else 1.0
        eta = el * (1 - share) / share if share > 0 else None
        tail = f", {self.postfix}" if self.postfix else ""
        return (f"{self.desc}: {self.n:g}/{self.total:g} {self.unit} ({100 * share:.0f}%), {el / 60:.1f} min elapsed"
                + ("" if eta is None or share >= 1 else f", ETA {eta / 60:.1f} min") + tail)

    def update(self, n: float = 1) -> None:
        self.n += n
        share = self.n / self.total if self.total else 1.0
        if share >= self.next and self.clock() - self.last_t >= self.min_s and share < 1:
            print(self._line(), file=self.stream, flush=True)
            self.last_t = self.clock()
            self.next = (int(share / self.every) + 1) * self.every

    def set_postfix_str(self, s: str = "", refresh: bool = True) -> None:
        self.postfix = s

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            print(self._line(), file=self.stream, flush=True)


def progress_bar(total: float, desc: str, unit: str = "it", stream=None, **tqdm_kw):
    """tqdm on a terminal, ``LineBar`` anywhere else: output that reads the same in a file."""
    import sys

    stream = stream or sys.stderr
    if stream.isatty():
        from tqdm import tqdm

        return tqdm(total=total, desc=desc, unit=unit, file=stream, **tqdm_kw)
    return LineBar(total, desc, unit, stream)
