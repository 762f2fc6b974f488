"""lit-switch paper: the job plan of every table, job keys, cells over seeds, subtask zones, and
one tiny end-to-end run (smoke models on the fake dataset) that writes results.md and figures,
on a local Ray of two CPUs and of one, in two stores: rerun, it reuses every job; report=true
writes the same from the store; one CPU from scratch gives the same numbers. (The plan as a
graph and its check against the data: tests/test_paper_plan.py; the Ray scheduling and a
two-node cluster: tests/test_paper_ray.py.)"""

from __future__ import annotations

import re
import shutil
from collections import Counter

import pytest

from lit_switch.config import load_config
from lit_switch.errors import UserError
from lit_switch.paper import jobs as J
from lit_switch.paper.cluster import NETNS, loopback_only
from lit_switch.paper.document import measured_json, measured_part
from lit_switch.paper.zones import skill_shares, zone_mask
from lit_switch.pipelines.paper import paper, plan


def _draws():
    """A held-out draw of the default world's play chains, every candidate taken as performable."""
    from lit_switch.data.generation import plan_sets
    from lit_switch.paper.heldout import draw_both

    return draw_both(plan_sets(0, 24), 6, 1, 2, lambda seq: True)


def test_the_default_plan_has_every_table_once_and_distinct_keys():
    cfg = load_config(["paper.heldout.protocols=[test,development]"])
    jobs = plan(cfg, _draws(), seed=0)
    by = Counter(j.group for j in jobs)
    R = 5  # paper.runs
    assert by == {"pretrain": 1, "main": 5 * R, "frozen": 5 * R, "heldout": 6 * R, "heldout_dev": 6 * R,
                  "table1": 3 + 2 * (2 * 3 + 3 * 3), "unseen": 3, "sensitivity": 2 * 12, "lookup": 5,
                  "probe": 5, "probe_transits": 5, "start": 5 * 4, "start_dev": 5 * 4,
                  "main_variants": 5 * R, "heldout_variants": 6 * R, "heldout_dev_variants": 6 * R}
    assert all(J.option(j, "probe.mode") == "transits" for j in jobs if j.group == "probe_transits")
    default = Counter(j.group for j in plan(load_config(), _draws(), seed=0))  # make paper: the development draw apart
    assert "heldout_dev" not in default and default == {k: v for k, v in by.items() if not k.startswith("heldout_dev")}
    assert len({j.key("w") for j in jobs}) == len(jobs)
    t1 = [j for j in jobs if j.group == "table1"]
    assert not any(j.labels.get("dataset") == "subtask_local" and j.labels.get("demos") == 1 for j in t1)  # = main's fist
    ten = next(j for j in t1 if j.labels.get("demos") == 10 and j.kind == "finetune")
    assert "finetune.skill_vae.epochs=50" in ten.overrides  # the same optimiser steps as one demo's 500 epochs
    assert sum(j.kind == "pretrain" for j in t1) == 3
    assert all("finetune_skills=false" in j.overrides for j in jobs if j.group == "frozen")
    for grp, protocol in (("main", "test"), ("frozen", "test"), ("heldout", "test"), ("table1", "test"),
                          ("start", "test"), ("lookup", "test"), ("probe", "test"), ("probe_transits", "test"),
                          ("heldout_dev", "development"),
                          ("unseen", "development"), ("sensitivity", "development"), ("start_dev", "development")):
        assert all(J.option(j, "protocol") == protocol for j in jobs if j.group == grp and j.kind != "pretrain"), grp


def test_a_cell_holds_runs_of_their_own_demo_seed_and_pretraining():
    cfg = load_config()
    mains = [j for j in plan(cfg, _draws(), seed=0) if j.group == "main" and j.labels["task"] == "task1"]
    runs = [{k: J.option(j, k) for k in ("demo_index", "seed", "pretrain_seed", "evaluate.seed", "test_seed")} for j in mains]
    assert [r["demo_index"] for r in runs] == ["0", "1", "2", "3", "4"]
    assert len({r["seed"] for r in runs}) == 5 and {r["test_seed"] for r in runs} == {"0"}
    assert [r["pretrain_seed"] for r in runs] == ["null", "1", "null", "1", "null"]  # 2 pretrainings, r mod 2
    other = [j for j in plan(load_config(["paper.seed=1"]), _draws(), seed=0) if j.group == "main"]
    assert not {J.option(j, "seed") for j in other} & {r["seed"] for r in runs}  # another base: other seeds
    assert {J.option(j, "pretrain_seed") for j in other} == {"1000", "1001"}
    assert {J.option(j, "test_seed") for j in other} == {"1"}


def test_the_start_jobs_probe_and_the_sigma_choice():
    cfg = load_config()
    jobs = {j.name: j for j in plan(cfg, _draws(), seed=0)}
    dev = [j for j in jobs.values() if j.group == "start_dev"]
    assert all("evaluate.stream=development" in j.overrides and "agents=[replay]" in j.overrides for j in dev)
    assert all(j.needs == () for j in dev)  # replay reads the demo alone
    st = [j for j in jobs.values() if j.group == "start"]
    assert all("evaluate.start=demo" in j.overrides and "protocol=test" in j.overrides for j in st)
    for j in [*st, *(j for j in jobs.values() if j.group == "probe")]:
        assert j.needs == (f"main/task={j.labels['task']}/run=0",)   # run 0's fine-tuned models
    p = cfg.paper
    tasks = ["task1", "task2"]
    replay = {(t, x): r for t in tasks for x, r in zip([0.0, 0.02, 0.05, 0.1], [1.0, 0.6, 0.2, 0.0], strict=True)}
    assert J.choose_sigma(p, replay) == 0.05                        # the first sigma replay fails at everywhere
    replay[("task2", 0.05)] = 0.3
    assert J.choose_sigma(p, replay) == 0.1
    assert J.choose_sigma(p, {("task1", x): 1.0 for x in p.start.sigmas}) == 0.1  # none qualifies: the largest
    demo = J.demo_table_jobs(p, 0.05, 0)
    assert [j.name for j in demo] == J.demo_table_names(p, 0) and len(demo) == 10
    assert all("evaluate.start_std=0.05" in j.overrides for j in demo)


def test_a_job_key_changes_with_its_world_and_overrides():
    a = J.Job("main", "evaluate", ("task=task1", "seed=0"))
    assert a.key("w1") == J.Job("main", "evaluate", ("seed=0", "task=task1")).key("w1")  # order-free
    assert a.key("w1") != a.key("w2")
    assert a.key("w1") != J.Job("main", "evaluate", ("task=task1", "seed=1")).key("w1")


def test_zones_are_the_crop_windows_around_completed_subtasks():
    ep = {"length": 60, "completed": [["microwave", 30]], "trace": {"policy": ["skill"] * 10 + ["gcbc"] * 50}}
    mask = zone_mask(ep)  # microwave window (-25, 14): steps 5..44
    assert [i for i, m in enumerate(mask) if m] == list(range(5, 45))
    s = skill_shares([ep])
    assert s["steps_in"] == 40 and s["steps_out"] == 20
    assert s["in"] == pytest.approx(5 / 40) and s["out"] == pytest.approx(5 / 20)


TINY = ("finetune.skill_vae.epochs=2", "finetune.distance.epochs=2", "finetune.gcbc.max_steps=5",
        "finetune.bc.max_steps=5", "finetune.classifier.max_steps=5", "evaluate.max_steps=12", "evaluate.workers=1",
        "paper.heldout.count=0",  # the fake dataset's 6 play sets hold one in-play chain: tests/test_paper_grid.py draws
        "paper.tasks=[task1]", "paper.table1.tasks=[task1]", "paper.table1.demos=[0,1]", "paper.unseen=[]",
        "paper.sensitivity.tasks=[task1]", "paper.sensitivity.alpha_scales=[1.0]",
        "paper.sensitivity.cls_thresholds=[0.5]", "paper.agents=[replay,nn,gcbc,fist,switch_cls,switch_vae]",
        "paper.probe.trials=1", "probe.min_budget=3", "probe.budget_factor=0.05", "paper.start.sigmas=[0.0,0.05]")


def _fresh_store(monkeypatch, folder, template) -> None:
    """Point this process at a new, empty store (as the mlflow_store fixture does)."""
    import mlflow

    folder.mkdir(parents=True)
    shutil.copy(template, folder / "mlflow.db")
    uri = f"sqlite:///{folder / 'mlflow.db'}"
    monkeypatch.setenv("MLFLOW_TRACKING_URI", uri)
    monkeypatch.delenv("MLFLOW_REGISTRY_URI", raising=False)  # mlflow.set_registry_uri left the first store's
    monkeypatch.chdir(folder.parent)
    mlflow.set_tracking_uri(uri)
    mlflow.set_registry_uri(uri)


@pytest.mark.slow  # 248 s, the default run's longest (docs/benchmarks.md, the test suite); .ci/run runs it after make test
@pytest.mark.xdist_group("ray")  # with tests/test_paper_ray.py's: one Ray at a time
@pytest.mark.skipif(not loopback_only(), reason="it starts Ray, which binds the machine's network address: run it in "
                    "a namespace with only loopback up, " + NETNS.replace("CMD", "pytest ..."))
def test_paper_writes_results_reuses_every_job_and_two_workers_give_the_numbers_of_one(
        mlflow_store, mlflow_template, smoke_cfg, fake_dataset, tmp_path, capsys, monkeypatch):
    """Store A: a local Ray of two CPUs (workers=2), then a rerun on one (all reused) and
    report=true; store B: one CPU from scratch. The four write-ups hold the same numbers."""
    from lit_switch.registry.store import client
    from lit_switch.stages.pretrain import pretrain
    from lit_switch.stages.resolve_fits import pretrain_spec

    pretrain(pretrain_spec(smoke_cfg(f"out={fake_dataset}")))
    base = ["preset=smoke", f"out={fake_dataset}", f"paper.out={tmp_path / 'docs'}", f"paper.logs={tmp_path / 'logs'}", *TINY]
    with pytest.raises(UserError, match=r"^(\d+) of \1 jobs are not in the store yet \(pretrain/pretrain_seed=1, .*\): "
                                        r"run them first"):
        paper([*base, "report=true"])
    capsys.readouterr()
    paper([*base, "workers=2", "paper.sensitivity.tasks=[]"])  # every job but the 4 of the sweep
    err = capsys.readouterr().err
    for chatter in ("GPU available", "TPU available", "litlogger", "Trainer.fit", "Registered model", "Created version",
                    "(pid=", "(pretrain/", "(main/"):
        assert chatter not in err, chatter  # Lightning's, MLflow's and Ray's worker lines stay in the jobs' logs
    ours = [line for line in err.splitlines() if line.strip()]
    assert all(line.startswith("paper") for line in ours), [x for x in ours if not x.startswith("paper")][:5]
    assert re.search(r"^paper: \d+ jobs: \d+ ran, \d+ reused, 0 failed; .* job-minutes against", err, re.M)
    log = tmp_path / "logs" / "smoke" / "base0" / "main__task=task1__run=0.log"
    assert "paper: main/task=task1/run=0: running (finetune" in log.read_text()  # the job's own lines, in its file
    run_id = re.search(r"main/task=task1/run=0: ran in .* \(run (\w+)\)", err)[1]
    assert [a.path for a in client(smoke_cfg()).list_artifacts(run_id, "logs")] == ["logs/main__task=task1__run=0.log"]
    part = paper([*base, "report=partial"]).read_text()
    assert "**Partial**: 4 jobs are not done yet" in part
    capsys.readouterr()
    assert paper([*base, "dry_run=true"]) is None
    rows = [line.split() for line in capsys.readouterr().out.splitlines() if line.split()[:1] in (["finetune"], ["evaluate"],
                                                                                               ["pretrain"], ["probe"])]
    to_run = sorted(r[3] for r in rows if r[2] == "to-run")
    assert len(to_run) == 4 and all(n.startswith("sensitivity/task=task1/") for n in to_run), to_run
    assert len(rows) == 24 and sum(r[2] == "stored" for r in rows) == 20
    assert [r[2] for r in rows if r[3].startswith("demo_")] == ["stored", "stored"]  # written once sigma is chosen
    assert "sensitivity/task=task1/param=cls_threshold/value=0.5" in part.split("## Jobs")[0]
    two = paper([*base, "workers=2"]).read_text()  # runs the sweep's 3, reuses the rest
    assert "Partial" not in two

    def section(text, title):
        return text.split(title, 1)[1].split("\n## ", 1)[0]
    for title in ("## Table 2", "## Table 3", "## Table 1", "## Success against the start distance"):
        assert section(part, title) == section(two, title), title  # the same numbers, the same runs
    assert "## Threshold sensitivity" not in part and "| 1.0 |" in section(two, "## Threshold sensitivity")
    for title in ("Table 1", "Table 2", "Table 3", "Figures 4 and 5", "Threshold sensitivity", "Look-up", "## Jobs",
                  "Tables 2-5 from the demo's own start", "Success against the start distance", "closed-loop probe",
                  "IQM and probability of improvement", "Test protocol", "Development protocol"):
        assert title in two
    import json

    res = json.loads((tmp_path / "docs" / "results.json").read_text())
    cell = res["tables"]["table2"]["task1"]["gcbc"]
    assert len(cell["runs"]) == 2 and {r["pretrain_seed"] for r in cell["runs"]} == {None, 1}  # R = 2 over P = 2
    assert {"pretrain_seed", "demo", "finetune_seed", "run_id", "success", "reward"} <= set(cell["runs"][0])
    assert cell["ci95"][0] <= cell["mean"] <= cell["ci95"][1]
    assert {"iqm", "probability_of_improvement", "best_switch"} <= set(res["aggregates"])
    assert res["protocol"]["runs"] == 2 and res["commit"]
    assert (tmp_path / "docs" / "img" / "profile.png").is_file()
    assert (tmp_path / "docs" / "img" / "switching-task1.png").stat().st_size > 1000
    assert (tmp_path / "docs" / "img" / "success.png").is_file()
    assert (tmp_path / "docs" / "img" / "start-distance.png").is_file()
    runs = [line.split("`")[1] for line in two.splitlines() if line.startswith("| main/")]
    assert runs and client(smoke_cfg()).get_run(runs[0]).data.tags["paper.job"].startswith("main/")
    capsys.readouterr()

    again = paper([*base, "workers=1"]).read_text()  # everything finished: nothing runs again
    err = capsys.readouterr().err
    assert " ran in " not in err and err.count("reused run") >= 5
    report = paper([*base, "report=true"]).read_text()
    assert measured_part(again) == measured_part(two) == measured_part(report)
    first = measured_json(json.loads((tmp_path / "docs" / "results.json").read_text()))

    _fresh_store(monkeypatch, tmp_path / "b" / "mlruns", mlflow_template)
    pretrain(pretrain_spec(smoke_cfg(f"out={fake_dataset}")))
    one = paper([*base, "workers=1", f"paper.out={tmp_path / 'docs-b'}"]).read_text()
    err = capsys.readouterr().err
    reused = [line for line in err.splitlines() if line.startswith("paper: [") and "reused run" in line]
    # the demo-centred Table 2 at the chosen sigma is the start sweep's evaluation at that sigma: the same job
    assert " ran in " in err and reused and all(re.match(r"paper: \[\d+/\d+\] demo_main/", line) for line in reused)
    assert "%" in one and measured_part(one) == measured_part(two)
    assert measured_json(json.loads((tmp_path / "docs-b" / "results.json").read_text())) == first


def test_make_paper_pretrains_the_default_only_where_its_plan_reads_it(mlflow_store, fake_dataset, tmp_path,
                                                                       monkeypatch, capsys):
    import lit_switch.pipelines.paper as P

    class Stop(Exception):
        pass

    called = []

    def fake_pretrain(spec):
        called.append(spec)
        raise Stop

    def stop(cfg):
        raise Stop

    monkeypatch.setattr(P, "pretrain", fake_pretrain)
    monkeypatch.setattr(P, "experiments", stop)  # the first step after the checks: no job runs
    base = ["preset=smoke", f"out={fake_dataset}", f"paper.out={tmp_path / 'docs'}", "workers=1", "paper.heldout.count=0",
            "paper.pretrain_default=true"]
    with pytest.raises(Stop):
        paper(base)  # base 0: its first pretraining is make pretrain's
    assert len(called) == 1
    with pytest.raises(Stop):
        paper([*base, "paper.seed=1"])  # a rerun base pretrains its own, as plan jobs
    assert len(called) == 1 and "reads the default pretraining (make pretrain's): not run" in capsys.readouterr().err


def test_the_dry_run_of_an_empty_store_marks_every_job_to_run_and_creates_nothing(mlflow_store, fake_dataset, tmp_path,
                                                                                  capsys):
    from mlflow.tracking import MlflowClient

    from lit_switch.paper.runner import experiments

    before = {e.name for e in MlflowClient().search_experiments()}
    base = ["preset=smoke", f"out={fake_dataset}", f"paper.out={tmp_path / 'docs'}", "paper.heldout.count=0", "dry_run=true"]
    assert paper(base) is None
    out = capsys.readouterr().out
    rows = [line.split() for line in out.splitlines() if line.split()[:1] in (["finetune"], ["evaluate"], ["pretrain"])]
    assert len(rows) > 20 and all(r[2] == "to-run" for r in rows)
    assert "nothing was run" in out and "stored:" not in out
    assert {e.name for e in MlflowClient().search_experiments()} == before and not (tmp_path / "docs").exists()
    experiments(load_config(base))  # the jobs' experiments, empty: the store is read, and holds none of them
    assert paper(base) is None
    got = capsys.readouterr()
    assert "looking up the plan's jobs in the store" in got.err and "stored:" not in got.out
    assert all(line.split()[2] == "to-run" for line in got.out.splitlines() if line.startswith(("finetune", "evaluate")))


def test_a_bad_plan_stops_before_any_job(mlflow_store, fake_dataset, tmp_path):
    from mlflow.tracking import MlflowClient

    base = ["preset=smoke", f"out={fake_dataset}", f"paper.out={tmp_path / 'docs'}", "workers=1", "paper.heldout.count=0"]
    with pytest.raises(UserError, match=r"has no version @pretrained-smoke: run `lit-switch pretrain preset=smoke"):
        paper(base)
    with pytest.raises(UserError, match=r"paper.cpus=0 paper.gpus=0: the Ray resources of each job are paper.cpus > 0"):
        paper([*base, "paper.cpus=0"])
    with pytest.raises(UserError, match=r"report=maybe is not a report mode: give report=true .* or report=partial"):
        paper([*base, "report=maybe"])
    for bad, msg in (("paper.runs=0", "give at least 1 run"), ("paper.pretrainings=3", "give 1..paper.runs"),
                     ("paper.declared=gcbc", "paper.declared=gcbc: give one of"),
                     ("paper.declared=switch_vae_stall", "a variant must be one of paper.variants"), ("paper.reuse=old", "give code"),
                     ("paper.heldout.protocols=[dev]", "protocols has dev: give a list of test and/or development"),
                     ("paper.heldout.where=[both]", "where has both: give a list of in_play and/or not_in_play")):
        with pytest.raises(UserError, match=msg):
            paper([*base, bad])
    assert not MlflowClient().search_runs([e.experiment_id for e in MlflowClient().search_experiments()])
