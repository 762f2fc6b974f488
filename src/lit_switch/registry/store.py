"""Where the MLflow store lives: tracking and registry in SQLite under ``mlruns/``.

Facts this rests on (measured on MLflow 3.18): the file
store raises in 3.18, so the default is ``sqlite:///<root>/mlruns/mlflow.db`` with artifacts in
``<root>/mlruns`` beside it; ``MLFLOW_TRACKING_URI`` points everything at a server or another
database instead. Two processes creating a fresh DB at once crash one of them, so the DB is
created here once, under a file lock, before any training (or DDP rank) touches it.

A shared server (``MLFLOW_TRACKING_URI=http://host:5000``, ``docs/registry.md``) keeps runs,
registry and artifacts (proxied by the server); only checkpoints stay local, in ``mlruns_dir``.
An unreachable server is a one-line error at once (MLflow itself retries for minutes).
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path
from urllib.parse import urlsplit

from omegaconf import DictConfig

from lit_switch.config import project_root
from lit_switch.errors import UserError
from lit_switch.signals import release_unwound
from lit_switch.specs.store import Store

SQLITE_PREFIX = "sqlite:///"
DB_NAME = "mlflow.db"
HTTP_PREFIXES = ("http://", "https://")
HEALTH_TIMEOUT_S = 5.0
_reached: set[str] = set()  # servers that answered, once per process

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")
os.environ.setdefault("MLFLOW_ENABLE_ARTIFACTS_PROGRESS_BAR", "false")


def mlruns_dir(cfg: Store | DictConfig) -> Path:
    """The local store folder: ``paths.mlruns`` (relative to the project root unless absolute), of a
    ``Store`` spec or of a config (the fits, which log their whole config, still hand that)."""
    mlruns = cfg.mlruns if isinstance(cfg, Store) else cfg.paths.mlruns
    return (project_root() / str(mlruns)).resolve()


def tracking_uri(cfg: Store | DictConfig) -> str:
    """``MLFLOW_TRACKING_URI`` if set, else the SQLite DB in ``mlruns_dir``."""
    env = os.environ.get("MLFLOW_TRACKING_URI")
    if env:
        return env
    return f"{SQLITE_PREFIX}{mlruns_dir(cfg) / DB_NAME}"


def registry_uri(cfg: Store | DictConfig) -> str:
    """``MLFLOW_REGISTRY_URI`` if set, else the tracking URI (registry in the same DB)."""
    return os.environ.get("MLFLOW_REGISTRY_URI") or tracking_uri(cfg)


def _sqlite_path(uri: str) -> Path | None:
    return Path(uri[len(SQLITE_PREFIX):]) if uri.startswith(SQLITE_PREFIX) else None


def sqlite_db(cfg: Store | DictConfig) -> Path | None:
    """The SQLite file of the tracking store, None for a tracking server."""
    return _sqlite_path(tracking_uri(cfg))


def local_dir(cfg: Store | DictConfig) -> Path:
    """The folder beside a SQLite store (artifacts, checkpoints), else ``mlruns_dir``.

    A test pointing ``MLFLOW_TRACKING_URI`` at ``sqlite:///<tmp>/mlflow.db`` thus keeps its
    artifacts and checkpoints in ``<tmp>`` too.
    """
    db = sqlite_db(cfg)
    return db.parent.resolve() if db is not None else mlruns_dir(cfg)


def artifact_location(cfg: Store | DictConfig, experiment: str) -> str | None:
    """Artifact root of a new experiment: ``<store>/<experiment>`` beside a SQLite DB; None lets a server decide."""
    if sqlite_db(cfg) is None:
        return None
    return (local_dir(cfg) / experiment).as_uri()


def checkpoints_dir(cfg: Store | DictConfig) -> Path:
    """Lightning checkpoints: ``<store>/checkpoints`` (inside git-ignored mlruns/, never the top level)."""
    return local_dir(cfg) / "checkpoints"


def check_server(uri: str) -> None:
    """UserError unless the tracking server ``uri`` answers ``/health`` (any HTTP reply counts:
    an auth error is the server's to report); checked once per process and URI."""
    import urllib.error
    import urllib.request

    if uri in _reached:
        return
    parts = urlsplit(uri)
    shown = f"{parts.scheme}://{parts.hostname}{f':{parts.port}' if parts.port else ''}"  # no credentials
    try:
        with urllib.request.urlopen(f"{shown}{parts.path.rstrip('/')}/health", timeout=HEALTH_TIMEOUT_S):
            pass
    except urllib.error.HTTPError:
        pass  # it answered
    except (urllib.error.URLError, OSError, ValueError) as e:
        reason = getattr(e, "reason", None) or e
        raise UserError(f"cannot reach the tracking server {shown} ({reason}): start it (mlflow server ...) "
                        "or unset MLFLOW_TRACKING_URI to use the local store") from None
    _reached.add(uri)


def _roll_back(dbapi_connection, connection_record, exception) -> None:
    """SQLAlchemy's pool ``invalidate`` event: roll back a SQLite connection a Ctrl-C / SIGTERM cut.

    A signal that lands inside sqlite3's ``execute`` of one of MLflow's writes raises a
    KeyboardInterrupt, which is no ``Exception``: SQLAlchemy does not roll the transaction back,
    it invalidates the connection and closes it. The statement the signal cut is still referenced
    from the traceback, so SQLite keeps the closed connection, and the write lock its transaction
    took, until that statement is freed; the FAILED mark that follows would wait out MLflow's
    20 s busy timeout and fail "database is locked". Rolled back here, just before the close,
    the lock goes with the transaction.
    """
    import sqlite3

    if isinstance(exception, KeyboardInterrupt) and isinstance(dbapi_connection, sqlite3.Connection):
        dbapi_connection.rollback()


def roll_back_interrupted_writes() -> None:
    """Install ``_roll_back`` on every SQLAlchemy pool of this process (once)."""
    from sqlalchemy import event
    from sqlalchemy.pool import Pool

    if not event.contains(Pool, "invalidate", _roll_back):
        event.listen(Pool, "invalidate", _roll_back)


def ensure_store(cfg: Store | DictConfig) -> str:
    """Create and migrate a missing SQLite DB once, serially (or check a server answers); set the
    MLflow URIs; roll back any write a signal cuts (``roll_back_interrupted_writes``); return the
    tracking URI."""
    import mlflow

    roll_back_interrupted_writes()

    uri = tracking_uri(cfg)
    db = _sqlite_path(uri)
    if db is not None and not db.exists():
        db.parent.mkdir(parents=True, exist_ok=True)
        with open(db.parent / f"{DB_NAME}.lock", "w") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)  # a second creator waits, then finds the DB made
            if not db.exists():
                from mlflow.tracking import MlflowClient

                MlflowClient(uri).search_experiments(max_results=1)  # creates and migrates
    if uri.startswith(HTTP_PREFIXES):
        check_server(uri)
    mlflow.set_tracking_uri(uri)
    mlflow.set_registry_uri(registry_uri(cfg))
    return uri


def client(cfg: Store | DictConfig):
    """An ``MlflowClient`` on the store (created if missing)."""
    from mlflow.tracking import MlflowClient

    return MlflowClient(tracking_uri=ensure_store(cfg), registry_uri=registry_uri(cfg))


def mark_failed(c, run_id: str, exc: BaseException) -> None:
    """Mark ``run_id`` FAILED after ``exc`` stopped it. For a Ctrl-C / SIGTERM, the store write it
    cut was rolled back when SQLAlchemy dropped the connection (``_roll_back``); what the unwound
    frames still hold is freed first (``signals.release_unwound``): the rollback alone missed some
    timed interrupts (docs/notes/scripts/interrupted_writes.py). A lock left behind would make
    this mark wait 20 s and fail "database is locked"."""
    release_unwound(exc)
    c.set_terminated(run_id, "FAILED")


def experiment_id(cfg: Store | DictConfig, name: str) -> str:
    """The id of experiment ``name``, created (artifacts beside the DB) if missing or deleted.

    Processes side by side (paper jobs, shards on other machines) may create it at once: the
    one that loses the race finds the winner's.
    """
    from mlflow.exceptions import MlflowException

    c = client(cfg)
    exp = c.get_experiment_by_name(name)
    if exp is not None and exp.lifecycle_stage != "deleted":
        return exp.experiment_id
    try:
        return c.create_experiment(name, artifact_location=artifact_location(cfg, name))
    except MlflowException:
        exp = c.get_experiment_by_name(name)
        if exp is None or exp.lifecycle_stage == "deleted":
            raise
        return exp.experiment_id
