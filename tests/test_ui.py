"""The MLflow UI (``lit-switch ui`` / ``make ui``) over a store our commands filled: its REST API
shows the pretraining and evaluation runs with their metrics, and the registered models with
their aliases, then the server stops."""

from __future__ import annotations

import json
import urllib.request

import pytest

from lit_switch.registry.ui import free_port, server_command, start, stop
from lit_switch.stages.resolve import evaluate_spec


def _get(url: str) -> dict:
    with urllib.request.urlopen(url, timeout=30) as r:
        return json.load(r)


def _post(url: str, body: dict) -> dict:
    req = urllib.request.Request(url, data=json.dumps(body).encode(), headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=30) as r:
        return json.load(r)


@pytest.mark.slow
def test_the_ui_serves_runs_metrics_and_registered_models(pretrained, mlflow_store, tmp_path):
    from lit_switch.pipelines.evaluate import evaluate

    res = evaluate(evaluate_spec(pretrained("agents=[replay,gcbc]", "demos=0")))
    proc, url = start(server_command(mlflow_store, free_port()), tmp_path / "ui.log")
    try:
        api = f"{url}/api/2.0/mlflow"
        exps = {e["name"]: e["experiment_id"] for e in _post(f"{api}/experiments/search", {"max_results": 50})["experiments"]}
        assert {"lit-switch-pretrain", "lit-switch-evaluate"} <= set(exps)
        pre = _post(f"{api}/runs/search", {"experiment_ids": [exps["lit-switch-pretrain"]],
                                           "filter": "tags.component = 'gcbc'"})["runs"]
        assert len(pre) == 1 and pre[0]["info"]["status"] == "FINISHED"
        hist = _get(f"{api}/metrics/get-history?run_id={pre[0]['info']['run_id']}&metric_key=train/loss")["metrics"]
        assert hist and all("value" in m for m in hist)
        ev = _post(f"{api}/runs/search", {"experiment_ids": [exps["lit-switch-evaluate"]],
                                          "filter": "tags.task = 'task1' and tags.kind = 'evaluation'"})["runs"]
        assert [r["info"]["run_id"] for r in ev] == [res["run_id"]]
        metrics = {m["key"] for m in ev[0]["data"]["metrics"]}
        assert {"gcbc.success_rate", "replay.mean_reward"} <= metrics
        models = {m["name"]: m for m in _get(f"{api}/registered-models/search?max_results=50")["registered_models"]}
        assert set(models) == {f"lit-switch-{c}" for c in ("skill_vae", "distance", "gcbc", "bc", "classifier")}
        assert all(a["alias"] == "pretrained-smoke" for m in models.values() for a in m.get("aliases", []))
        with urllib.request.urlopen(f"{url}/", timeout=30) as r:  # the UI page itself
            assert b"<html" in r.read(2000).lower()
    finally:
        stop(proc)
    assert proc.poll() is not None


def test_lit_switch_ui_execs_the_one_server_command_over_the_store(mlflow_store, monkeypatch):
    from lit_switch.cli import main
    from lit_switch.registry import ui

    seen = []
    monkeypatch.setattr(ui.os, "execv", lambda path, argv: seen.append(argv))
    assert main(["ui", "--port", "5123"]) == 0
    (argv,) = seen
    assert argv == server_command(mlflow_store, 5123)
    assert "127.0.0.1" in argv and f"sqlite:///{mlflow_store.resolve() / 'mlflow.db'}" in argv
