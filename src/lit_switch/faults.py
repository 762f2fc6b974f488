"""One line naming the fix for the faults of the machine rather than of the input.

The CLI prints ``fault_message(e)`` for an exception that is not a ``UserError`` when it
recognises it: a locked, read-only or unopenable SQLite tracking store (MLflow waits 5-20 s on
a lock, then raises ``MlflowException: (sqlite3.OperationalError) database is locked``), a full
disk (ENOSPC, EDQUOT) or an unwritable folder (EACCES, EPERM, EROFS). Anything else stays
``<type>: <first line>`` with a pointer to ``--debug``.
"""

from __future__ import annotations

import errno
import os

STORE_FAULTS = (
    ("database is locked",
     "is locked by another process (MLflow gave up waiting for it): let the other process finish "
     "or stop it (another lit-switch or mlflow command, an open sqlite3 shell), then rerun"),
    ("readonly database",
     "is read-only: make the DB file and its folder writable (chmod u+w) or point MLFLOW_TRACKING_URI "
     "at a writable store, then rerun"),
    ("unable to open database file",
     "cannot be opened or created: make its folder writable (paths.mlruns=... or MLFLOW_TRACKING_URI), then rerun"),
)
DISK_FAULTS = {
    errno.ENOSPC: "free some space or write elsewhere (out=... / paths.mlruns=...), then rerun",
    errno.EDQUOT: "free some space or write elsewhere (out=... / paths.mlruns=...), then rerun",
    errno.EACCES: "choose a writable folder (out=... / paths.mlruns=...) or fix its permissions, then rerun",
    errno.EPERM: "choose a writable folder (out=... / paths.mlruns=...) or fix its permissions, then rerun",
    errno.EROFS: "choose a folder on a writable file system (out=... / paths.mlruns=...), then rerun",
}
RESUME = "; `lit-switch pretrain ... resume=true` continues an interrupted pretraining"


def _chain(e: BaseException):
    seen = set()
    while e is not None and id(e) not in seen:
        seen.add(id(e))
        yield e
        e = e.__cause__ or e.__context__


def _store() -> str:
    """The tracking store in use, as a path for SQLite (what the user can chmod or delete)."""
    uri = os.environ.get("MLFLOW_TRACKING_URI", "")
    try:
        import mlflow

        uri = mlflow.get_tracking_uri() or uri
    except ImportError:
        pass
    return uri[len("sqlite:///"):] if uri.startswith("sqlite:///") else uri or "the tracking store"


def fault_message(e: BaseException) -> str | None:
    """The one-line message for a recognised fault of the store or the disk, else None."""
    for x in _chain(e):
        text = str(x)
        for needle, fix in STORE_FAULTS:
            if needle in text:
                return f"the tracking store {_store()} {fix}{RESUME}"
        if isinstance(x, OSError) and x.errno in DISK_FAULTS:
            where = f" writing {x.filename}" if x.filename else ""
            return f"{os.strerror(x.errno)}{where}: {DISK_FAULTS[x.errno]}"
    return None
