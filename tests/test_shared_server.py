"""A teammate on a shared tracking server (``MLFLOW_TRACKING_URI=http://host:port``): a local
``mlflow server`` process (SQLite backend and proxied artifacts in tmp, a free port, one worker)
gets a smoke model registered through our code, listed, promoted and pulled; nothing lands in a
local store. An unreachable server is a one-line error at once."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest
import torch

from lit_switch.cli import main

MLFLOW = Path(sys.executable).parent / "mlflow"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def shared_server(tmp_path):
    """``http://127.0.0.1:<port>`` of a fresh ``mlflow server``; stopped (its process group) after the test."""
    root = tmp_path / "server"
    root.mkdir()
    port = free_port()
    cmd = [str(MLFLOW), "server", "--backend-store-uri", f"sqlite:///{root / 'mlflow.db'}",
           "--artifacts-destination", str(root / "artifacts"), "--host", "127.0.0.1", "--port", str(port),
           "--workers", "1"]
    log = open(root / "server.log", "w")
    proc = subprocess.Popen(cmd, cwd=root, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 180
        while True:
            try:
                with urllib.request.urlopen(f"{url}/health", timeout=2):
                    break
            except OSError:
                if proc.poll() is not None or time.monotonic() > deadline:
                    pytest.fail(f"mlflow server did not start: {(root / 'server.log').read_text()[-2000:]}")
                time.sleep(1)
        yield url, root
    finally:
        os.killpg(proc.pid, signal.SIGTERM)  # the server and its worker
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        log.close()


@pytest.mark.slow
def test_register_list_promote_and_pull_through_a_shared_server(shared_server, tmp_path, monkeypatch,
                                                                 fake_dataset, capsys):
    from lit_switch.registry.load import load_component
    from lit_switch.registry.pull import load_pulled

    url, root = shared_server
    work = tmp_path / "teammate"
    work.mkdir()
    monkeypatch.setenv("MLFLOW_TRACKING_URI", url)
    monkeypatch.delenv("MLFLOW_REGISTRY_URI", raising=False)
    monkeypatch.chdir(work)
    assert main(["pretrain", "preset=smoke", f"out={fake_dataset}", "components=[bc]",
                 "trainer.progress_bar=false", f"paths.mlruns={work / 'local'}"]) == 0
    capsys.readouterr()
    assert main(["models", "list", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert [(r["name"], r["version"], r["aliases"], r["preset"]) for r in rows] == [
        ("lit-switch-bc", 1, ["pretrained-smoke"], "smoke")]
    assert main(["models", "promote", "bc", "1", "shared"]) == 0
    assert main(["models", "pull", "bc@shared", "--to", str(work / "pulled"), "--json"]) == 0
    info = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert info["aliases"] == ["pretrained-smoke", "shared"] and info["version"] == 1

    s = torch.randn(3, 30)
    ref = load_component("models:/lit-switch-bc/1")
    assert torch.equal(load_pulled(work / "pulled", "bc").act(s), ref.act(s))
    assert list((root / "artifacts").rglob("MLmodel"))                 # the artifacts live on the server
    assert not list(work.rglob("mlflow.db")) and not (work / "mlruns").exists()   # no local store
    assert list((work / "local" / "checkpoints").iterdir())             # only checkpoints stay local


def test_an_unreachable_server_is_a_one_line_error_at_once(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"http://127.0.0.1:{free_port()}")
    monkeypatch.chdir(tmp_path)
    t0 = time.monotonic()
    assert main(["models", "list"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot reach the tracking server http://127.0.0.1:" in err[0]
    assert "unset MLFLOW_TRACKING_URI" in err[0] and time.monotonic() - t0 < 30
