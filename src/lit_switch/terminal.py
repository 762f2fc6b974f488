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
