"""The MLflow registry: store location, log + register + alias, listing, loading by alias."""

from __future__ import annotations

import json

import pytest
import torch

from lit_switch.errors import UserError
from lit_switch.registry import store
from lit_switch.registry.listing import list_versions
from lit_switch.registry.load import load_component, model_uri, pull
from lit_switch.registry.log import log_and_register, registered_name, weights_digest


def _net(seed: int) -> torch.nn.Module:
    torch.manual_seed(seed)
    net = torch.nn.Sequential(torch.nn.Linear(3, 2))
    net.register_buffer("state_mean", torch.tensor([1.0, 2.0, 3.0]))
    return net


def _run(cfg) -> str:
    c = store.client(cfg)
    exp = store.experiment_id(cfg, str(cfg.registry.experiment))
    return c.create_run(exp).info.run_id


def test_default_store_is_sqlite_under_mlruns(smoke_cfg, monkeypatch):
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    cfg = smoke_cfg()
    root = store.project_root()
    assert store.tracking_uri(cfg) == f"sqlite:///{root / 'mlruns' / 'mlflow.db'}"
    assert store.checkpoints_dir(cfg) == root / "mlruns" / "checkpoints"
    assert store.artifact_location(cfg, "e") == (root / "mlruns" / "e").as_uri()
    monkeypatch.setenv("MLFLOW_TRACKING_URI", "http://127.0.0.1:5000")
    assert store.tracking_uri(cfg) == "http://127.0.0.1:5000"
    assert store.artifact_location(cfg, "e") is None  # the server decides
    assert store.checkpoints_dir(cfg) == root / "mlruns" / "checkpoints"


def test_ensure_store_creates_a_missing_db_once(smoke_cfg, tmp_path, monkeypatch):
    db = tmp_path / "new" / "mlflow.db"
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{db}")
    cfg = smoke_cfg()
    store.ensure_store(cfg)
    assert db.is_file() and store.local_dir(cfg) == db.parent
    size = db.stat().st_size
    store.ensure_store(cfg)  # an existing DB is opened, not re-created
    assert db.stat().st_size == size


def test_an_experiment_another_process_creates_meanwhile_is_found_not_an_error(mlflow_store, smoke_cfg, monkeypatch):
    """Paper jobs side by side: both see no experiment, both create it; the loser takes the winner's."""
    from mlflow.tracking import MlflowClient

    cfg = smoke_cfg()
    winner = store.client(cfg).create_experiment("raced")
    real = MlflowClient.get_experiment_by_name
    calls = []

    def first_blind(self, name):
        calls.append(name)
        return None if len(calls) == 1 else real(self, name)  # our look came before the other's create

    monkeypatch.setattr(MlflowClient, "get_experiment_by_name", first_blind)
    assert store.experiment_id(cfg, "raced") == winner and len(calls) == 2


def test_model_uri():
    from lit_switch.config import load_config

    cfg = load_config()
    assert model_uri("gcbc", "pretrained", cfg) == "models:/lit-switch-gcbc@pretrained"
    assert model_uri("lit-switch-bc", "x", cfg) == "models:/lit-switch-bc@x"
    assert model_uri("models:/lit-switch-bc/3", "x", cfg) == "models:/lit-switch-bc/3"


def test_register_alias_list_and_load(mlflow_store, smoke_cfg, tmp_path):
    cfg = smoke_cfg()
    run1, run2 = _run(cfg), _run(cfg)
    tags = {"dataset_fingerprint": "abc123", "dataset_split": "subtask_local", "seed": "0"}
    assert log_and_register(cfg, _net(1), "gcbc", run1, tags) == 1
    assert log_and_register(cfg, _net(2), "gcbc", run2, tags) == 2
    assert log_and_register(cfg, _net(3), "bc", run1, tags) == 1

    rows = list_versions(cfg, ("gcbc", "bc"))
    assert [(r["component"], r["version"], r["aliases"]) for r in rows] == [
        ("gcbc", 1, []), ("gcbc", 2, ["pretrained"]), ("bc", 1, ["pretrained"])]
    assert rows[0]["uri"] == "models:/lit-switch-gcbc/1" and rows[0]["run_id"] == run1
    assert rows[1]["tags"]["dataset_fingerprint"] == "abc123" and rows[1]["tags"]["component"] == "gcbc"
    assert registered_name(cfg, "gcbc") == rows[0]["name"] == "lit-switch-gcbc"
    assert len(list(mlflow_store.rglob("MLmodel"))) == 3  # artifacts stay inside the test's store

    got = load_component("gcbc", alias="pretrained", cfg=cfg)  # the alias: version 2
    want = _net(2)
    assert torch.equal(got[0].weight, want[0].weight)
    assert torch.equal(got.state_mean, torch.tensor([1.0, 2.0, 3.0]))
    assert not got.training and not any(p.requires_grad for p in got.parameters())
    old = load_component("models:/lit-switch-gcbc/1", cfg=cfg)
    assert torch.equal(old[0].weight, _net(1)[0].weight)
    assert (pull("bc", tmp_path / "pulled", alias="pretrained", cfg=cfg) / "MLmodel").is_file()
    assert rows[0]["preset"] == "smoke" and rows[0]["finetuned_from"] is None  # preset: cfg's, by default
    digests = [r["tags"]["weights_digest"] for r in rows]
    assert digests[0] == weights_digest(_net(1)) and len(set(digests)) == 3  # bit-identical weights, same digest
    assert rows[0]["tags"]["torch_cpu"] == torch.backends.cpu.get_cpu_capability()


def test_the_weights_digest_sees_one_changed_bit_and_buffers():
    a, b = _net(1), _net(1)
    assert weights_digest(a) == weights_digest(b)
    with torch.no_grad():
        b[0].weight.view(-1)[0] = torch.nextafter(b[0].weight.view(-1)[0], torch.tensor(9.0))
    assert weights_digest(a) != weights_digest(b)
    c = _net(1)
    c.state_mean += 1
    assert weights_digest(a) != weights_digest(c)
    bn = torch.nn.BatchNorm1d(3)  # a 0-d int64 buffer (num_batches_tracked)
    before = weights_digest(bn)
    bn.train()(torch.randn(4, 3))
    assert weights_digest(bn) != before


def test_load_missing_model_is_a_user_error(mlflow_store, smoke_cfg):
    with pytest.raises(UserError, match="lit-switch pretrain"):
        load_component("gcbc", cfg=smoke_cfg())
    with pytest.raises(UserError, match=r"models:/lit-switch-gcbc@pretrained-smoke \("):  # the preset's alias
        load_component("gcbc", cfg=smoke_cfg())


def test_models_list_cli(mlflow_store, smoke_cfg, capsys):
    from lit_switch.cli import main

    assert main(["models", "list", "--json"]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1]) == []
    cfg = smoke_cfg()
    log_and_register(cfg, _net(1), "classifier", _run(cfg), {})
    assert main(["models", "list", "--json"]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1]) == [
        {"component": "classifier", "name": "lit-switch-classifier", "version": 1,
         "aliases": ["pretrained"], "preset": "smoke", "finetuned_from": None,
         "uri": "models:/lit-switch-classifier/1"}]
    assert main(["models", "list"]) == 0
    table = capsys.readouterr().out.splitlines()
    assert table[0].split() == ["component", "name", "version", "aliases", "preset", "finetuned_from", "uri"]
    assert table[1].split() == ["classifier", "lit-switch-classifier", "1", "pretrained", "smoke", "-",
                                "models:/lit-switch-classifier/1"]


def _last_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("lit-switch: error: "), err  # one line, no traceback
    return err[0]


def test_models_list_shows_preset_and_what_a_version_was_finetuned_from(mlflow_store, smoke_cfg, capsys):
    from lit_switch.cli import main

    cfg = smoke_cfg()
    log_and_register(cfg, _net(1), "gcbc", _run(cfg), {})
    ft = smoke_cfg("registry.alias=task1-1demo-s0-smoke")
    log_and_register(ft, _net(2), "gcbc", _run(cfg), {"finetuned_from": "models:/lit-switch-gcbc/1"})
    assert main(["models", "list", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert [(r["version"], r["aliases"], r["preset"], r["finetuned_from"]) for r in rows] == [
        (1, ["pretrained"], "smoke", None), (2, ["task1-1demo-s0-smoke"], "smoke", "models:/lit-switch-gcbc/1")]
    assert main(["models", "list"]) == 0
    table = capsys.readouterr().out.splitlines()
    assert table[2].split()[3:6] == ["task1-1demo-s0-smoke", "smoke", "models:/lit-switch-gcbc/1"]


def test_promote_moves_an_alias_and_refuses_unknown_names_on_one_line(mlflow_store, smoke_cfg, capsys):
    from lit_switch.cli import main

    cfg = smoke_cfg()
    for seed in (1, 2):
        log_and_register(cfg, _net(seed), "gcbc", _run(cfg), {})   # @pretrained on version 2

    def aliases():
        return {r["version"]: r["aliases"] for r in list_versions(cfg, ("gcbc",))}

    assert main(["models", "promote", "gcbc", "1", "pretrained"]) == 0
    assert capsys.readouterr().out.strip() == "lit-switch-gcbc @pretrained -> version 1 (was version 2)"
    assert main(["models", "promote", "lit-switch-gcbc", "2", "best"]) == 0   # the full name works too
    assert capsys.readouterr().out.strip() == "lit-switch-gcbc @best -> version 2 (was unset)"
    assert aliases() == {1: ["pretrained"], 2: ["best"]}
    assert torch.equal(load_component("gcbc", alias="pretrained", cfg=cfg)[0].weight, _net(1)[0].weight)

    for argv, words in ((["oven", "1", "x"], "no registered model lit-switch-oven (registered: gcbc)"),
                        (["gcbc", "9", "x"], "lit-switch-gcbc has no version 9 (versions: 1, 2)"),
                        (["gcbc", "one", "x"], "is not a number"),
                        (["gcbc", "1", "a/b"], "bad alias 'a/b'"),
                        (["gcbc", "1", "latest"], "reserved")):
        assert main(["models", "promote", *argv]) == 2
        line = _last_error(capsys)
        assert words in line, line
    assert aliases() == {1: ["pretrained"], 2: ["best"]}             # nothing moved
    assert "models list" in line or "pick another alias" in line
