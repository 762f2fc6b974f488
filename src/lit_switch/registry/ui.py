"""The MLflow UI over the project's store: the one ``mlflow server`` command (``make ui``,
``lit-switch ui``), started in the background for tests and screenshots, and stopped again.

The UI binds to 127.0.0.1 only and serves the SQLite store ``<mlruns>/mlflow.db`` with the
artifacts beside it, so the runs, curves, tables, figures and registered models of every
``pretrain`` / ``finetune`` / ``evaluate`` / ``paper`` command show up as they were logged.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def server_command(store: Path, port: int, artifacts: str = "root") -> list[str]:
    """``mlflow server`` over ``store`` (a folder holding mlflow.db) on 127.0.0.1:``port``.

    artifacts: ``root`` serves the artifacts beside the DB as the runs recorded them (the UI of
    our own store); ``proxy`` makes the server own them under ``store/artifacts`` (a shared
    tracking server that clients upload to over http).
    """
    store = Path(store).resolve()
    mlflow = Path(sys.executable).with_name("mlflow")
    art = ["--default-artifact-root", str(store)] if artifacts == "root" else \
        ["--artifacts-destination", str(store / "artifacts")]
    return [str(mlflow), "server", "--backend-store-uri", f"sqlite:///{store / 'mlflow.db'}", *art,
            "--host", "127.0.0.1", "--port", str(port), "--workers", "1"]


def start(cmd: list[str], log: Path, timeout_s: float = 180) -> tuple[subprocess.Popen, str]:
    """Start ``cmd`` in its own process group and wait for ``/health``; (process, base url)."""
    port = cmd[cmd.index("--port") + 1]
    url = f"http://127.0.0.1:{port}"
    out = open(log, "w")
    proc = subprocess.Popen(cmd, cwd=log.parent, stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
    out.close()  # the child holds its own copy
    deadline = time.monotonic() + timeout_s
    while True:
        try:
            with urllib.request.urlopen(f"{url}/health", timeout=2):
                return proc, url
        except OSError:
            if proc.poll() is not None or time.monotonic() > deadline:
                stop(proc)
                raise RuntimeError(f"mlflow server did not start: {log.read_text()[-2000:]}") from None
            time.sleep(1)


def stop(proc: subprocess.Popen) -> None:
    """SIGTERM the server and its workers (its process group), SIGKILL after 30 s."""
    try:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=30)
    except ProcessLookupError:
        pass
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)


def serve(cfg, port: int) -> None:
    """Replace this process with the UI over ``cfg``'s SQLite store (``lit-switch ui``; Ctrl-C stops it)."""
    from lit_switch.errors import UserError
    from lit_switch.registry.store import ensure_store, sqlite_db, tracking_uri

    ensure_store(cfg)
    db = sqlite_db(cfg)
    if db is None:
        raise UserError(f"MLFLOW_TRACKING_URI points at a server ({tracking_uri(cfg).split('@')[-1]}): open that server's own UI")
    cmd = server_command(db.parent, port)
    print(f"MLflow UI on http://127.0.0.1:{port} over {db.parent} (Ctrl-C stops it)", file=sys.stderr)
    os.execv(cmd[0], cmd)
