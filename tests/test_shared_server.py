"""A teammate on a shared tracking server (``MLFLOW_TRACKING_URI=http://host:port``): a local
``mlflow server`` process (SQLite backend and proxied artifacts in tmp, a free port, one worker)
gets a smoke model registered through our code, listed, promoted and pulled; nothing lands in a
local store. An unreachable server is a one-line error at once."""

from __future__ import annotations

import json
import time

import pytest
import torch

from lit_switch.cli import main
from lit_switch.registry.ui import free_port


@pytest.mark.slow
def test_register_list_promote_and_pull_through_a_shared_server(tracking_server, tmp_path, monkeypatch,
                                                                 fake_dataset, capsys):
    from lit_switch.registry.load import load_component
    from lit_switch.registry.pull import load_pulled

    url, root = tracking_server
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
