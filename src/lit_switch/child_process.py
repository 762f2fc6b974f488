"""Work done in child processes and reported to the parent on a pipe.

Used by ``stages.parallel_fit`` (components fitted side by side), which starts its children
from multiprocessing's forkserver, cheap once the server runs. The server is started by the first child of a Python process and hands
every later child ITS environment and working folder, not the parent's current ones: a caller
that has since pointed ``MLFLOW_TRACKING_URI`` at another store (tests do, per test) would see
the old store in the child. So a child ``adopt``s the parent's ``context()`` first.

A child reports ``outcome(fn, ...)``: ``("done", value)`` or the failure as a kind and one line,
which the parent raises again with ``raise_failure``: a UserError stays a UserError (exit 2 and
its fix), Ctrl-C / SIGTERM stays an interruption, anything else is a RuntimeError naming what failed.
"""

from __future__ import annotations

import os
import signal

from lit_switch.errors import UserError


def context() -> dict:
    """What a child needs of this process: its environment and working folder."""
    return {"env": dict(os.environ), "cwd": os.getcwd()}


def adopt(ctx: dict) -> None:
    """Take the parent's environment and working folder (see the module docstring)."""
    os.environ.clear()
    os.environ.update(ctx["env"])
    os.chdir(ctx["cwd"])


def first_line(e: BaseException) -> str:
    text = str(e).strip()
    return f"{type(e).__name__}: {text.splitlines()[0] if text else ''}"


def outcome(fn, *args) -> tuple[str, object]:
    """``("done", fn(*args))``, or ``(kind, message)`` for ``raise_failure``: user_error | interrupted | error."""
    try:
        return "done", fn(*args)
    except UserError as e:
        return "user_error", str(e)
    except (KeyboardInterrupt, SystemExit):  # Lightning turns Ctrl-C in a fit into sys.exit(1)
        return "interrupted", ""
    except BaseException as e:  # noqa: BLE001 - reported to the parent, which raises it
        return "error", first_line(e)


def raise_failure(kind: str, message: str, what: str) -> None:
    """Raise a child's failure in the parent: ``what`` names the work (``a pretraining process``)."""
    if kind == "user_error":
        raise UserError(message)
    if kind == "interrupted":
        raise KeyboardInterrupt
    raise RuntimeError(f"{what} failed: {message}")


def terminate(procs) -> None:
    """SIGTERM every live child: under ``signals.unwinding`` its run is marked FAILED and stays resumable."""
    for p in procs:
        if p.is_alive():
            os.kill(p.pid, signal.SIGTERM)
