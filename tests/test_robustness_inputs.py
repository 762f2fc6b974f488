"""Typos on the command line and models that do not fit: exit 2, one line, before any work.

Config: an unknown key, preset, task, subtask or agent, and a task with a repeated subtask, for
each command that takes them, refused before a store or dataset is touched. Registry: a model
name, alias or version that does not exist, a version of the wrong component for an agent's
role, and models trained on another state view than ``data.state_view``, each refused before
any episode runs (no evaluation run logged) and before any fine-tuned version is registered.
"""

from __future__ import annotations

import mlflow
import pytest
from test_data_errors import run as refused  # exit 2, one stderr line: that line

from lit_switch.registry.listing import list_versions


@pytest.mark.parametrize("cmd, bad, words", [
    ("pretrain", "no_such_key=1", "bad config override"),
    ("finetune", "gcbc.nope=3", "bad config override"),
    ("evaluate", "preset=huge", "unknown preset 'huge': use one of"),
    ("data generate", "experiment=huge", "unknown preset 'huge'"),
    ("evaluate", "task=task9", "unknown target task 'task9'"),
    ("finetune", "task=task0", "unknown target task 'task0'"),
    ("evaluate", "task=MW-K-OV-HC", "unknown subtask 'OV'"),
    ("finetune", "task=MW-K-K-HC", "repeats kettle"),
    ("evaluate", "task=[kettle,microwave,kettle,'light switch']", "repeats kettle"),
    ("evaluate", ("task=task1", "agents=[gcbc,oracle]"), "unknown agent(s) ['oracle']"),
    ("finetune", ("task=task1", "agents=[fist2]"), "unknown agent(s) ['fist2']"),
    ("pretrain", "components=[oven]", "unknown component(s) ['oven']"),
])
def test_config_typos_are_refused_before_any_work(cmd, bad, words, tmp_path, monkeypatch, fake_dataset, capsys):
    db = tmp_path / "store" / "mlflow.db"
    monkeypatch.setenv("MLFLOW_TRACKING_URI", f"sqlite:///{db}")
    monkeypatch.chdir(tmp_path)
    out = f"out={tmp_path / 'data'}" if cmd == "data generate" else f"out={fake_dataset}"
    msg = refused(capsys, *cmd.split(), "preset=smoke", out, *((bad,) if isinstance(bad, str) else bad))
    assert words in msg, msg
    assert not db.exists() and sorted(p.name for p in tmp_path.iterdir()) == []   # no store, no data


EVAL = ("evaluate", "preset=smoke", "task=task1", "demos=0", "agents=[gcbc]", "seeds=1", "evaluate.max_steps=5",
        "evaluate.workers=1", "trainer.progress_bar=false")


@pytest.mark.parametrize("bad, words", [
    ("evaluate.models.gcbc=models:/lit-switch-nope/1", "cannot load models:/lit-switch-nope/1"),
    ("evaluate.models.gcbc=models:/lit-switch-gcbc/99", "cannot load models:/lit-switch-gcbc/99"),
    ("evaluate.models.gcbc=models:/lit-switch-gcbc@nope", "cannot load models:/lit-switch-gcbc@nope"),
    ("registry.alias=nope", "lit-switch-gcbc has no version @nope-smoke (for gcbc)"),  # a preset qualifies the alias
    ("registry.prefix=other-", "other-gcbc has no version @pretrained-smoke"),
    ("evaluate.models.gcbc=models:/lit-switch-bc/1", "models:/lit-switch-bc/1 is a BC, not a GCBC (gcbc)"),
    ("data.state_view=full", "models:/lit-switch-gcbc/1 was trained on data.state_view=positions, but this run "
                             "sets data.state_view=full"),
])
def test_models_that_do_not_exist_or_fit_are_refused_before_any_episode(bad, words, registered, fake_dataset, capsys):
    msg = refused(capsys, *EVAL, f"out={fake_dataset}", bad)
    assert words in msg, msg
    assert "lit-switch models list" in msg or "data.state_view" in msg or "point evaluate.models" in msg
    runs = mlflow.search_runs(search_all_experiments=True, output_format="list")
    assert [r for r in runs if r.data.tags.get("kind") == "evaluation"] == []   # no evaluation run


@pytest.mark.parametrize("bad, words", [
    ("finetune.source_alias=nope", "lit-switch-gcbc has no version @nope to fine-tune"),
    ("data.state_view=full", "was trained on data.state_view=positions"),
])
def test_finetune_from_a_missing_or_unfit_source_registers_nothing(bad, words, registered, fake_dataset, capsys):
    before = list_versions(registered)
    msg = refused(capsys, "finetune", "preset=smoke", f"out={fake_dataset}", "task=task1", "demos=1",
                  "finetune.components=[gcbc]", "finetune.gcbc.max_steps=2", "finetune.evaluate=false",
                  "trainer.progress_bar=false", bad)
    assert words in msg, msg
    assert list_versions(registered) == before
    runs = mlflow.search_runs(search_all_experiments=True, output_format="list")
    assert {r.info.status for r in runs if r.data.tags.get("kind") == "finetune"} <= {"FAILED"}
