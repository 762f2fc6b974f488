"""finetune -> registry -> evaluate end to end on a fake dataset in a per-test store (smoke sizes):
versions, aliases and tags; reuse on a rerun; demos=0; frozen skills; a short seeded evaluation of
every agent in the kitchen logged to MLflow; the CLI's JSON line."""

from __future__ import annotations

import json

import pytest

from lit_switch.agents.build import AGENTS
from lit_switch.cli import main
from lit_switch.errors import UserError
from lit_switch.pipelines.evaluate import evaluate
from lit_switch.registry.listing import list_versions
from lit_switch.registry.store import client
from lit_switch.stages.finetune import finetune
from lit_switch.stages.resolve import evaluate_spec
from lit_switch.stages.resolve_fits import finetune_spec


def versions(cfg):
    return {(v["component"], v["version"]): v for v in list_versions(cfg)}


def test_finetune_registers_versions_with_alias_tags_and_evaluates_every_agent(pretrained):
    cfg = pretrained()
    out = finetune(finetune_spec(cfg))
    vs = versions(cfg)
    for comp in ("skill_vae", "distance", "gcbc", "bc", "classifier"):  # every component, as the paper (Sec. 4.3)
        v = vs[(comp, 2)]
        assert v["aliases"] == ["task1-1demo-s0-smoke"] and v["preset"] == "smoke"
        assert v["finetuned_from"] == f"models:/lit-switch-{comp}/1"
        assert v["tags"]["finetuned_from"] == f"models:/lit-switch-{comp}/1"
        assert len(v["tags"]["demo_fingerprint"]) == 16 and v["tags"]["task"] == "task1"
    res = out["evaluation"]
    assert list(res["agents"]) == list(AGENTS) and res["seeds"] == 2
    assert res["models"]["skills"] == "models:/lit-switch-skill_vae/2"
    assert res["models"]["scan_oldvae"] == "models:/lit-switch-skill_vae/1"
    assert res["models"]["classifier"] == "models:/lit-switch-classifier/2"
    assert res["alpha"]["switch_vae"]["calibrated_on"] == "demo"          # the fine-tuned VAE's own windows
    assert res["alpha"]["switch_oldvae"]["calibrated_on"] == "offline"
    for m in res["agents"].values():
        lo, hi = m["success_ci95"]
        assert 0 <= lo <= m["success_rate"] <= hi <= 1 and 0 <= m["mean_reward"] <= 4
    assert res["agents"]["fist"]["skill_share"] == 1.0 and res["agents"]["gcbc"]["skill_share"] == 0.0
    last = out["components"][-1]  # the evaluation runs when the last fit ends; its time is not the fit's
    assert last["component"] == "classifier" and last["fit_s"] < res["wall_s"]
    run = client(cfg).get_run(out["run_id"])             # the result lands in the fine-tuning run
    assert "gcbc.success_rate" in run.data.metrics and run.info.status == "FINISHED"
    assert run.data.tags["model.skills"] == "models:/lit-switch-skill_vae/2"
    assert run.data.tags["kind"] == "finetune"           # the evaluation does not relabel its host run (UI filters)
    arts = {a.path for a in client(cfg).list_artifacts(out["run_id"], "evaluation")}
    assert {"evaluation/results.json", "evaluation/table.md", "evaluation/episodes.json"} <= arts

    again = finetune(finetune_spec(cfg))                                 # same settings: reused, nothing new
    assert all(r["reused"] for r in again["components"]) and len(versions(cfg)) == len(vs)

    skill_params = client(cfg).get_run(out["components"][0]["run_id"]).data.params
    assert skill_params["ft.demo_share"] == "0.1" and skill_params["ft.optimizer"] == "radam"  # what the module used
    alone = finetune(finetune_spec(pretrained("finetune.components=[skill_vae]", "finetune.evaluate=false",
                                "finetune.skill_vae.demo_share=1.0")))   # the demo alone (paper C.2): a new version
    rec, = alone["components"]
    assert not rec["reused"] and rec["version"] == 3
    assert client(cfg).get_run(rec["run_id"]).data.params["ft.demo_share"] == "1.0"
    slow = finetune(finetune_spec(pretrained("finetune.components=[gcbc]", "finetune.evaluate=false", "finetune.gcbc.lr=5e-5")))
    rec, = slow["components"]                             # another lr: a new version, fitted at that lr
    assert not rec["reused"] and client(cfg).get_run(rec["run_id"]).data.params["ft.lr"] == "5e-05"


def test_gcbc_ema_registers_the_average_and_a_vanishing_decay_the_last_weights(pretrained):
    import torch

    from lit_switch.registry.load import load_component

    def fit(*extra):
        out = finetune(finetune_spec(pretrained("finetune.components=[gcbc]", "finetune.evaluate=false", "finetune.gcbc.max_steps=20",
                                  "trainer.steps_per_call=1", *extra)))
        rec, = out["components"]
        mod = load_component(f"models:/lit-switch-gcbc/{rec['version']}", cfg=pretrained())
        return rec, torch.cat([p.detach().flatten() for p in mod.parameters()])

    _, last = fit("finetune.gcbc.ema=null")
    rec, avg = fit("finetune.gcbc.ema=0.5")
    _, tiny = fit("finetune.gcbc.ema=1e-9")
    assert torch.isfinite(avg).all() and not torch.allclose(avg, last)   # the average of the last steps, not the last
    assert torch.allclose(tiny, last, atol=1e-6)                            # decay -> 0: the average is the last step
    c = client(pretrained())
    assert c.get_run(rec["run_id"]).data.params["ft.ema"] == "0.5"

    def runs():
        return len(c.search_runs([e.experiment_id for e in c.search_experiments()]))

    before = runs()
    with pytest.raises(UserError, match=r"finetune.gcbc.ema=1.5: give a decay in \(0, 1\)"):
        finetune(finetune_spec(pretrained("finetune.components=[gcbc]", "finetune.evaluate=false", "finetune.gcbc.ema=1.5")))
    assert runs() == before                                  # refused before the store is touched


def test_demos_zero_registers_nothing_and_frozen_skills_use_pretrained(pretrained):
    out = finetune(finetune_spec(pretrained("demos=0", "agents=[fist,switch_vae]")))
    assert out["components"] == [] and all(v == 1 for _, v in versions(pretrained()))
    assert out["evaluation"]["models"]["skills"] == "models:/lit-switch-skill_vae/1"
    finetune(finetune_spec(pretrained("finetune.evaluate=false")))
    res = evaluate(evaluate_spec(pretrained("finetune_skills=false", "agents=[fist,switch_vae,gcbc]")))
    assert res["models"]["skills"] == "models:/lit-switch-skill_vae/1"      # Tables 3 and 5
    assert res["models"]["scan_vae"] == "models:/lit-switch-skill_vae/2"    # VAE still scans with the fine-tuned one
    assert res["models"]["gcbc"] == "models:/lit-switch-gcbc/2"


def test_evaluate_cli_prints_one_json_line_and_is_seeded(pretrained, fake_dataset, capsys):
    args = ["evaluate", "preset=smoke", f"out={fake_dataset}", "task=task1", "demos=0", "agents=[replay,fist]",
            "seeds=2", "evaluate.max_steps=8", "evaluate.workers=1", "trainer.progress_bar=false"]

    def run(*extra):
        assert main(args + list(extra) + ["--json"]) == 0
        out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
        c = client(pretrained())
        return out, json.load(open(c.download_artifacts(out["run_id"], "evaluation/episodes.json")))

    first, eps1 = run()
    assert first["task"] == "task1" and first["seeds"] == 2 and set(first["agents"]) == {"replay", "fist"}
    assert set(first["agents"]["fist"]) >= {"success_rate", "success_ci95", "mean_reward", "reward_ci95",
                                            "ordered_success_rate", "mean_length"}
    second, eps2 = run()
    assert first["agents"] == second["agents"] and eps1 == eps2             # same seeds, same traces
    _, eps3 = run("evaluate.seed=1")                                         # another evaluation stream
    assert {e["seed"] for e in eps3["fist"]}.isdisjoint(e["seed"] for e in eps1["fist"])
    workers, eps4 = run("evaluate.workers=2")                # registered versions copied into 2 env workers
    assert workers["agents"] == first["agents"] and eps4 == eps1


def test_bad_agent_task_and_missing_models_are_one_line_errors(pretrained, mlflow_store, smoke_cfg, fake_dataset):
    with pytest.raises(UserError, match=r"unknown agent\(s\) \['oracle'\]"):
        evaluate(evaluate_spec(pretrained("agents=[gcbc,oracle]")))
    with pytest.raises(UserError, match="repeats kettle"):
        evaluate(evaluate_spec(pretrained("task=K-K-MW-BB")))
    with pytest.raises(UserError, match="no model is registered as @nope"):
        evaluate(evaluate_spec(pretrained("evaluate.alias=nope", "agents=[gcbc]")))
    with pytest.raises(UserError, match=r"run `lit-switch finetune task=task1 demos=1` first"):
        evaluate(evaluate_spec(pretrained("agents=[gcbc]")))                    # demos=1 but nothing fine-tuned yet
    for bad, msg in (("seeds=0", "seeds=0"), ("retrieval.metric=cosine", "retrieval.metric"),
                     ("fist.replan_every=0", "replan_every"), ("switch.alpha_mode=median", "alpha_mode"),
                     ("switch.auto_scale=0", "auto_scale")):
        with pytest.raises(UserError, match=msg):
            evaluate(evaluate_spec(pretrained(bad, "demos=0")))
    with pytest.raises(UserError, match="is a GCBC, not a SkillVAE"):
        evaluate(evaluate_spec(pretrained("agents=[fist]", "evaluate.models.skills=models:/lit-switch-gcbc/1")))
    before = len(versions(pretrained()))
    with pytest.raises(UserError, match=r"finetune.skill_vae.demo_share=1.5 is outside \(0, 1\]"):
        finetune(finetune_spec(pretrained("finetune.skill_vae.demo_share=1.5")))
    assert len(versions(pretrained())) == before                # nothing fine-tuned or registered
    exp = client(pretrained()).get_experiment_by_name("lit-switch-finetune")
    assert exp is None or not client(pretrained()).search_runs([exp.experiment_id])   # no run left behind


def test_a_sequence_outside_the_paper_is_recorded_finetuned_and_evaluated(pretrained, fake_dataset):
    out = finetune(finetune_spec(pretrained("task=[microwave,'bottom burner','top burner','slide cabinet']",
                              "agents=[replay,gcbc,switch_cls]", "finetune.components=[gcbc]")))
    assert out["alias"] == "MW-BB-TB-SC-1demo-s0-smoke"
    assert out["evaluation"]["tasks"] == ["microwave", "bottom burner", "top burner", "slide cabinet"]
    assert list((fake_dataset / "targets-cache").glob("MW-BB-TB-SC-*.npz"))      # the expert's demo, cached
    res = evaluate(evaluate_spec(pretrained("task=MW-BB-TB-SC", "agents=[gcbc]", "seeds=1")))   # same task, other spelling
    assert res["models"]["gcbc"] == f"models:/lit-switch-gcbc/{out['components'][0]['version']}"


def test_readme_pull_snippet_runs_as_printed(pretrained, mlflow_store, tmp_path):
    """The README's plain-MLflow snippet, verbatim, in a fresh shell at a project root (cwd).

    The README names the default preset's alias; the smoke fine-tuning here registers
    @task1-1demo-s0-smoke, so its version is promoted to @task1-1demo-s0 first, as a user would."""
    import os
    import re
    import subprocess
    import sys
    from pathlib import Path

    out = finetune(finetune_spec(pretrained("finetune.components=[gcbc]", "finetune.evaluate=false")))
    assert main(["models", "promote", "gcbc", str(out["components"][0]["version"]), "task1-1demo-s0"]) == 0
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    block = next(b for b in re.findall(r"```bash\n(.*?)```", readme, re.S) if "MLFLOW_TRACKING_URI" in b)
    env = {k: v for k, v in os.environ.items() if not k.startswith("MLFLOW_TRACKING")}
    (tmp_path / ".venv/bin").mkdir(parents=True)                       # the project's venv, as `make` builds it
    (tmp_path / ".venv/bin/activate").write_text(f'export PATH="{Path(sys.executable).parent}:$PATH"\n')
    out = subprocess.run(["bash", "-c", block], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "GCBC" in out.stdout
    assert not (tmp_path / "mlflow.db").exists()                        # no stray default store
