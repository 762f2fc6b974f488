"""``lit-switch pretrain`` end to end on a fake dataset into a per-test MLflow store:
registration, loading in a fresh Python, re-runs, resume after a failure, and DDP (slow)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import lightning as L
import mlflow
import pytest

from lit_switch.errors import UserError
from lit_switch.registry.listing import list_versions
from lit_switch.registry.store import client
from lit_switch.stages import pretrain as P
from lit_switch.stages.resolve_fits import check_pretrain, pretrain_spec

ALL = ("skill_vae", "distance", "gcbc", "bc", "classifier")

LOAD_ALL = r"""
import json, torch, mlflow.pytorch
out = {}
torch.manual_seed(0)
s, g = torch.randn(4, 30), torch.randn(4, 30)
def load(c):
    return mlflow.pytorch.load_model(f"models:/lit-switch-{c}@pretrained-smoke", map_location="cpu")
vae = load("skill_vae")
mu, _ = vae.encode(torch.randn(4, 11, 30), torch.randn(4, 10, 9))
out["skill_vae"] = [list(mu.shape), list(vae.decode(s, vae.infer_z(s, g, sample=False)).shape),
                    list(vae.reconstruction_error(torch.randn(4, 11, 30), torch.randn(4, 10, 9)).shape)]
out["distance"] = [list(load("distance").distance(s, g).shape)]
out["gcbc"] = [list(load("gcbc").act(s, g).shape)]
out["bc"] = [list(load("bc").act(s).shape)]
out["classifier"] = [list(load("classifier").score(s, g).shape)]
out["mean"] = load("gcbc").state_mean.tolist()
print(json.dumps(out))
"""


def _cfg(smoke_cfg, fake_dataset, *extra):
    return smoke_cfg(f"out={fake_dataset}", *extra)


def test_bad_selection_is_a_user_error(smoke_cfg):
    with pytest.raises(UserError, match=r"unknown component\(s\) \['oven'\]"):
        check_pretrain(smoke_cfg("components=[gcbc,oven]"))
    with pytest.raises(UserError, match="dataset=ideal needs task="):
        check_pretrain(smoke_cfg("dataset=ideal"))
    with pytest.raises(UserError, match="unknown dataset"):
        check_pretrain(smoke_cfg("dataset=play"))
    assert check_pretrain(smoke_cfg("dataset=ideal", "task=task2", "components=[bc]")) == ["bc"]
    from lit_switch.cli import main

    assert main(["pretrain", "preset=smoke", "components=[oven]"]) == 2
    assert main(["pretrain", "preset=smoke", "gcbc.no_such_key=1"]) == 2


def test_smoke_pretrain_registers_all_five_loadable_in_a_fresh_python(mlflow_store, smoke_cfg, fake_dataset):
    cfg = _cfg(smoke_cfg, fake_dataset)
    res = P.pretrain(pretrain_spec(cfg))
    assert [(r["component"], r["version"], r["skipped"]) for r in res] == [(c, 1, False) for c in ALL]
    rows = list_versions(cfg, ALL)
    assert [(r["component"], r["name"], r["version"], r["aliases"]) for r in rows] == [
        (c, f"lit-switch-{c}", 1, ["pretrained-smoke"]) for c in ALL]  # the smoke preset's own alias
    fp = json.loads((fake_dataset / "manifest.json").read_text())["fingerprint"]
    c = client(cfg)
    for r, row in zip(res, rows, strict=True):
        assert row["run_id"] == r["run_id"]
        assert row["tags"]["dataset_fingerprint"] == fp and row["tags"]["dataset_split"] == "subtask_local"
        assert row["preset"] == "smoke" and row["finetuned_from"] is None
        run = c.get_run(r["run_id"])
        assert run.info.status == "FINISHED" and run.data.tags["component"] == r["component"]
        assert run.data.params[f"cfg.{r['component']}.max_steps"] == "20"
        assert "train/loss" in run.data.metrics and "val/loss" in run.data.metrics
        assert len(c.get_metric_history(r["run_id"], "train/loss")) == 4  # steps 5, 10, 15, 20
        assert "config.yaml" in [a.path for a in c.list_artifacts(r["run_id"])]
    # checkpoints inside the store, none at the project's top level
    assert len(list((mlflow_store / "checkpoints").glob("*/last.ckpt"))) == 5
    assert not (mlflow_store.parent / "lightning_logs").exists()

    # each version loads by its alias in a fresh Python with its methods and normaliser
    env = {**os.environ, "MLFLOW_TRACKING_URI": os.environ["MLFLOW_TRACKING_URI"]}
    out = subprocess.run([sys.executable, "-c", LOAD_ALL], capture_output=True, text=True, env=env,
                         cwd="/", timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["skill_vae"] == [[4, 10], [4, 9], [4]]
    assert got["distance"] == [[4]] and got["gcbc"] == [[4, 9]] and got["bc"] == [[4, 9]]
    assert got["classifier"] == [[4]]
    vae = mlflow.pytorch.load_model("models:/lit-switch-gcbc@pretrained-smoke")
    assert got["mean"] == vae.state_mean.tolist() and any(m != 0.0 for m in got["mean"])

    # a plain re-run trains again: a new version takes the alias, the old one stays
    again = P.pretrain(pretrain_spec(_cfg(smoke_cfg, fake_dataset, "components=[gcbc]")))
    assert again[0]["version"] == 2 and again[0]["run_id"] != res[2]["run_id"]
    gcbc = [r for r in list_versions(cfg, ALL) if r["component"] == "gcbc"]
    assert [(r["version"], r["aliases"]) for r in gcbc] == [(1, []), (2, ["pretrained-smoke"])]


def test_ideal_dataset_of_a_task(mlflow_store, smoke_cfg, fake_dataset):
    res = P.pretrain(pretrain_spec(_cfg(smoke_cfg, fake_dataset, "dataset=ideal", "task=task1", "components=[bc]")))
    man = json.loads((fake_dataset / "manifest.json").read_text())
    tags = client(smoke_cfg()).get_run(res[0]["run_id"]).data.tags
    assert (tags["dataset_split"], tags["task"]) == ("ideal", "task1")
    assert int(tags["episodes"]) == man["splits"]["ideal-task1"]["episodes"] < man["splits"]["play"]["episodes"]
    aliases = client(smoke_cfg()).get_registered_model("lit-switch-bc").aliases
    assert {k: int(v) for k, v in aliases.items()} == {"pretrained-smoke-ideal-task1": 1}  # @pretrained untouched


def test_smoke_pretrain_leaves_the_default_pretrained_alias_where_it_was(mlflow_store, smoke_cfg, fake_dataset):
    """Issue 8: `lit-switch pretrain experiment=smoke` after `make all` must not move @pretrained."""
    import torch

    from lit_switch.cli import main
    from lit_switch.components import BC
    from lit_switch.config import load_config
    from lit_switch.registry.load import load_component
    from lit_switch.registry.log import log_and_register
    from lit_switch.registry.store import experiment_id

    default = load_config()                                   # a default-preset version, as make all leaves it
    c = client(default)
    run = c.create_run(experiment_id(default, str(default.registry.experiment))).info.run_id
    torch.manual_seed(0)
    assert log_and_register(default, BC(30), "bc", run, {}) == 1
    assert main(["pretrain", "experiment=smoke", f"out={fake_dataset}", "components=[bc]",
                 "trainer.progress_bar=false"]) == 0
    rows = list_versions(default, ("bc",))
    assert [(r["version"], r["aliases"], r["preset"]) for r in rows] == [
        (1, ["pretrained"], "default"), (2, ["pretrained-smoke"], "smoke")]
    def first(m):
        return next(m.parameters())

    got = load_component("bc", cfg=default)                   # what every later @pretrained load gets
    assert torch.equal(first(got), first(load_component("models:/lit-switch-bc/1")))
    assert not torch.equal(first(got), first(load_component("bc", cfg=smoke_cfg())))   # @pretrained-smoke: v2


class _FailAt(L.Callback):
    """Raises after optimiser step ``step`` (an interruption; its last.ckpt is at step 10)."""

    def __init__(self, step: int) -> None:
        self.step = step

    def on_train_batch_end(self, trainer, *args) -> None:
        if trainer.global_step == self.step:
            raise RuntimeError("simulated crash")


class _FirstStep(L.Callback):
    def __init__(self) -> None:
        self.first: int | None = None

    def on_train_batch_start(self, trainer, *args) -> None:
        if self.first is None:
            self.first = trainer.global_step


def test_resume_continues_the_interrupted_run_without_duplicates(mlflow_store, smoke_cfg, fake_dataset, monkeypatch):
    build = P.build_trainer
    probe = _FirstStep()

    def crashing(cfg, name, ckpt_dir, logger, callbacks=()):
        extra = [_FailAt(15)] if name == "bc" else []
        return build(cfg, name, ckpt_dir, logger, [*callbacks, *extra])

    monkeypatch.setattr(P, "build_trainer", crashing)
    with pytest.raises(RuntimeError, match="simulated crash"):
        P.pretrain(pretrain_spec(_cfg(smoke_cfg, fake_dataset, "components=[gcbc,bc]")))
    cfg = _cfg(smoke_cfg, fake_dataset, "components=[gcbc,bc]", "resume=true")
    assert [(r["component"], r["version"]) for r in list_versions(cfg, ALL)] == [("gcbc", 1)]
    crashed = [r for r in mlflow.search_runs(search_all_experiments=True, output_format="list")
               if r.data.tags.get("component") == "bc"]
    assert len(crashed) == 1 and crashed[0].info.status == "FAILED"

    monkeypatch.setattr(P, "build_trainer", lambda cfg, name, d, lg, cbs=(): build(cfg, name, d, lg, [*cbs, probe]))
    res = P.pretrain(pretrain_spec(cfg))
    assert [(r["component"], r["skipped"], r["resumed"], r["version"]) for r in res] == [
        ("gcbc", True, False, 1), ("bc", False, True, 1)]
    assert res[1]["run_id"] == crashed[0].info.run_id  # the same MLflow run, continued
    assert probe.first == 10  # from the step-10 checkpoint, not from 0
    assert [(r["component"], r["version"]) for r in list_versions(cfg, ALL)] == [("gcbc", 1), ("bc", 1)]
    run = client(cfg).get_run(res[1]["run_id"])
    assert run.info.status == "FINISHED"
    steps = [m.step for m in client(cfg).get_metric_history(res[1]["run_id"], "train/loss")]
    assert sorted(set(steps)) == [4, 9, 14, 19]  # one curve across both fits
    # resuming again changes nothing
    assert all(r["skipped"] for r in P.pretrain(pretrain_spec(cfg)))


def test_the_store_knows_a_registered_fit_when_its_local_files_are_gone(mlflow_store, smoke_cfg, fake_dataset):
    """Another machine on the same server has no run.json: resume=true finds the fit by its
    run_key in the store (skipped, no second version), and so does registered_fits."""
    import shutil

    cfg = _cfg(smoke_cfg, fake_dataset, "components=[bc]", "resume=true")
    assert P.registered_fits(pretrain_spec(cfg)) is None                  # nothing yet
    first = P.pretrain(pretrain_spec(cfg))[0]
    shutil.rmtree(mlflow_store / "checkpoints")
    again = P.pretrain(pretrain_spec(cfg))[0]
    assert (again["skipped"], again["run_id"], again["version"]) == (True, first["run_id"], 1)
    assert [(r["component"], r["run_id"], r["version"]) for r in P.registered_fits(pretrain_spec(cfg))] == [("bc", first["run_id"], 1)]
    assert P.registered_fits(pretrain_spec(_cfg(smoke_cfg, fake_dataset, "components=[bc]", "bc.max_steps=21"))) is None  # another fit
    assert [r["version"] for r in list_versions(cfg, ("bc",))] == [1]


@pytest.mark.slow
def test_a_fit_interrupted_on_one_machine_resumes_on_another_from_the_servers_checkpoint(
        tracking_server, tmp_path, monkeypatch, smoke_cfg, fake_dataset):
    """Machine A crashes bc at step 15 (its step-10 checkpoint is logged to the run on the server);
    machine B, with no local files, continues the same run from step 10 and registers version 1."""
    from mlflow.tracking import MlflowClient

    from lit_switch.stages.trainer import CKPT_ARTIFACT

    url, _ = tracking_server
    monkeypatch.setenv("MLFLOW_TRACKING_URI", url)
    monkeypatch.delenv("MLFLOW_REGISTRY_URI", raising=False)
    monkeypatch.chdir(tmp_path)
    build, probe = P.build_trainer, _FirstStep()
    monkeypatch.setattr(P, "build_trainer", lambda cfg, name, d, lg, cbs=(): build(cfg, name, d, lg, [*cbs, _FailAt(15)]))
    with pytest.raises(RuntimeError, match="simulated crash"):
        P.pretrain(pretrain_spec(_cfg(smoke_cfg, fake_dataset, "components=[bc]", f"paths.mlruns={tmp_path / 'a'}")))
    crashed = MlflowClient(url).search_runs([MlflowClient(url).get_experiment_by_name("lit-switch-pretrain").experiment_id])
    assert [r.info.status for r in crashed] == ["FAILED"]
    assert CKPT_ARTIFACT in [f.path for f in MlflowClient(url).list_artifacts(crashed[0].info.run_id, "last")]

    monkeypatch.setattr(P, "build_trainer", lambda cfg, name, d, lg, cbs=(): build(cfg, name, d, lg, [*cbs, probe]))
    b = tmp_path / "b"
    res = P.pretrain(pretrain_spec(_cfg(smoke_cfg, fake_dataset, "components=[bc]", "resume=true", f"paths.mlruns={b}")))[0]
    assert (res["resumed"], res["run_id"], res["version"]) == (True, crashed[0].info.run_id, 1)
    assert probe.first == 10 and (b / "checkpoints").is_dir()


@pytest.mark.slow
def test_ddp_two_cpu_processes(mlflow_store, fake_dataset):
    """``trainer.strategy=ddp trainer.devices=2``: Lightning re-launches the command per rank."""
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    cmd = [sys.executable, "-m", "lit_switch.cli", "pretrain", "preset=smoke", f"out={fake_dataset}",
           "components=[gcbc,skill_vae]", "trainer.strategy=ddp", "trainer.devices=2",
           "trainer.progress_bar=false"]
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert [(r["component"], r["version"]) for r in res] == [("gcbc", 1), ("skill_vae", 1)]
    runs = mlflow.search_runs(search_all_experiments=True, output_format="list")
    assert sorted(r.data.tags["component"] for r in runs) == ["gcbc", "skill_vae"]  # no rank-1 runs
    assert all(r.info.status == "FINISHED" for r in runs)
