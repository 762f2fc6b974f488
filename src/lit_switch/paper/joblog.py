"""A job's own log file: everything its process writes while it runs, at the file-descriptor level.

A paper job runs in a Ray worker, where Lightning, MLflow, tqdm and the job's own lines write to
the process's stdout and stderr (Python's streams and C code alike). ``captured(path)`` points
file descriptors 1 and 2 at ``path`` for the job's duration and back after it, so the driver's
terminal shows none of it and the file holds all of it (a worker runs one task at a time). The
path is ``<paper.logs>/<preset>/<job name>.log``, relative to the project root on each node.
"""

from __future__ import annotations

import contextlib
import os
import sys
from pathlib import Path

TAIL = 20  # the last lines of a failed job's log the driver shows


def log_path(folder: str | Path, job_name: str) -> Path:
    """The log file of ``job_name`` (``main/task=task1/run=0`` -> ``main__task=task1__run=0.log``) in ``folder``."""
    return Path(folder) / (job_name.replace("/", "__") + ".log")


@contextlib.contextmanager
def captured(path: Path):
    """Fds 1 and 2, and ``sys.stdout``/``sys.stderr``, written to ``path`` (truncated) inside the block."""
    path.parent.mkdir(parents=True, exist_ok=True)
    for s in (sys.stdout, sys.stderr):
        s.flush()
    saved, streams = [os.dup(1), os.dup(2)], (sys.stdout, sys.stderr)
    with open(path, "w", buffering=1) as f:
        try:
            os.dup2(f.fileno(), 1)
            os.dup2(f.fileno(), 2)
            sys.stdout = sys.stderr = f  # where something replaced the streams with objects of its own
            yield path
        finally:
            with contextlib.suppress(Exception):
                f.flush()
            sys.stdout, sys.stderr = streams
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)


def tail(path: Path | str | None, n: int = 20) -> list[str]:
    """The last ``n`` lines of ``path`` ([] where it does not exist), with tqdm's carriage-return
    redraws reduced to their last state."""
    if path is None or not Path(path).is_file():
        return []
    text = Path(path).read_text(errors="replace")
    lines = [line.rsplit("\r", 1)[-1] for line in text.splitlines()]
    return [line for line in lines if line.strip()][-n:]
