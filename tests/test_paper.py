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
from types import SimpleNamespace

import pytest

from lit_switch.config import load_config
from lit_switch.errors import UserError
from lit_switch.paper import jobs as J
from lit_switch.paper.cells import cell
from lit_switch.paper.cluster import NETNS, loopback_only
from lit_switch.paper.document import measured_part
from lit_switch.paper.zones import skill_shares, zone_mask
from lit_switch.pipelines.paper import best_switch, paper, plan


def test_the_default_plan_has_every_table_once_and_distinct_keys():
    cfg = load_config()
    jobs = plan(cfg)
    by = Counter(j.group for j in jobs)
    assert by == {"main": 5, "frozen": 5, "table1": 6 + 3 + 9, "unseen": 3, "sensitivity": 2 * 11,
                  "probe": 5, "start": 5 * 4, "start_dev": 5 * 4}
    assert len({j.key("w") for j in jobs}) == len(jobs)
    t1 = [j for j in jobs if j.group == "table1"]
    assert not any(j.labels.get("dataset") == "subtask_local" and j.labels.get("demos") == 1 for j in t1)  # = main's fist
    ten = next(j for j in t1 if j.labels.get("demos") == 10 and j.kind == "finetune")
    assert "finetune.skill_vae.epochs=50" in ten.overrides  # the same optimiser steps as one demo's 500 epochs
    assert sum(j.kind == "pretrain" for j in t1) == 3
    assert all("finetune_skills=false" in j.overrides for j in jobs if j.group == "frozen")


def test_the_start_jobs_probe_and_the_sigma_choice():
    cfg = load_config()
    jobs = {j.name: j for j in plan(cfg)}
    dev = [j for j in jobs.values() if j.group == "start_dev"]
    assert all("evaluate.stream=development" in j.overrides and "agents=[replay]" in j.overrides for j in dev)
    st = [j for j in jobs.values() if j.group == "start"]
    assert all("evaluate.start=demo" in j.overrides and "evaluate.stream=development" not in j.overrides for j in st)
    for j in [*st, *dev, *(j for j in jobs.values() if j.group == "probe")]:
        assert j.needs == (f"main/task={j.labels['task']}/seed=0",)   # the main fine-tuning's models
    p = cfg.paper
    tasks = ["task1", "task2"]
    replay = {(t, x): r for t in tasks for x, r in zip([0.0, 0.02, 0.05, 0.1], [1.0, 0.6, 0.2, 0.0], strict=True)}
    assert J.choose_sigma(p, replay) == 0.05                        # the first sigma replay fails at everywhere
    replay[("task2", 0.05)] = 0.3
    assert J.choose_sigma(p, replay) == 0.1
    assert J.choose_sigma(p, {("task1", x): 1.0 for x in p.start.sigmas}) == 0.1  # none qualifies: the largest
    demo = J.demo_table_jobs(p, 0.05)
    assert [j.name for j in demo] == J.demo_table_names(p) and len(demo) == 10
    assert all("evaluate.start_std=0.05" in j.overrides for j in demo)


def test_a_job_key_changes_with_its_world_and_overrides():
    a = J.Job("main", "evaluate", ("task=task1", "seed=0"))
    assert a.key("w1") == J.Job("main", "evaluate", ("seed=0", "task=task1")).key("w1")  # order-free
    assert a.key("w1") != a.key("w2")
    assert a.key("w1") != J.Job("main", "evaluate", ("task=task1", "seed=1")).key("w1")


def _rec(agent, successes, rewards, run="r"):
    eps = [{"success": s, "reward": r} for s, r in zip(successes, rewards, strict=True)]
    return SimpleNamespace(run_id=run, episodes={agent: eps}, result={"agents": {agent: {}}},
                           job=J.Job("main", "finetune", (), {"task": "task1", "seed": 0}))


def test_a_cell_pools_episodes_over_seeds_and_reports_their_spread():
    c = cell([_rec("gcbc", [1, 1, 0, 0], [4, 4, 2, 2], "a"), _rec("gcbc", [0, 0, 0, 0], [1, 1, 1, 1], "b")], "gcbc")
    assert c.success == pytest.approx(0.25) and c.episodes == 8 and c.seeds == 2
    assert c.reward == pytest.approx(2.0) and c.seed_sd == pytest.approx(0.25)
    assert 0 < c.ci[0] < 0.25 < c.ci[1] < 1 and c.runs == ["a", "b"]
    one = cell([_rec("gcbc", [1, 0], [4, 3])], "gcbc")
    assert one.seed_sd is None and "±" not in one.text() and one.text().startswith("50% [")
    assert cell([_rec("gcbc", [1], [4])], "fist") is None


def test_zones_are_the_crop_windows_around_completed_subtasks():
    ep = {"length": 60, "completed": [["microwave", 30]], "trace": {"policy": ["skill"] * 10 + ["gcbc"] * 50}}
    mask = zone_mask(ep)  # microwave window (-25, 14): steps 5..44
    assert [i for i, m in enumerate(mask) if m] == list(range(5, 45))
    s = skill_shares([ep])
    assert s["steps_in"] == 40 and s["steps_out"] == 20
    assert s["in"] == pytest.approx(5 / 40) and s["out"] == pytest.approx(5 / 20)


def test_best_switch_is_the_highest_mean_success():
    recs = [_rec("switch_vae", [1, 0], [4, 3]), _rec("switch_cls", [0, 0], [3, 3])]
    for r in recs:
        r.result = {"agents": dict.fromkeys(r.episodes)}
    assert best_switch(recs, ["task1"]) == "switch_vae"


TINY = ("finetune.skill_vae.epochs=2", "finetune.distance.epochs=2", "finetune.gcbc.max_steps=5",
        "finetune.bc.max_steps=5", "seeds=2", "evaluate.max_steps=12", "evaluate.workers=1",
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
    from lit_switch.pipelines.pretrain import pretrain
    from lit_switch.registry.store import client

    pretrain(smoke_cfg(f"out={fake_dataset}"))
    base = ["preset=smoke", f"out={fake_dataset}", f"paper.out={tmp_path / 'docs'}", *TINY]
    with pytest.raises(UserError, match=r"^17 of 17 jobs are not in the store yet \(main/task=task1/seed=0, .*\): run "
                                        r"them first"):
        paper([*base, "report=true"])
    paper([*base, "workers=2", "paper.sensitivity.tasks=[]"])  # every job but the 3 of the sweep
    part = paper([*base, "report=partial"]).read_text()
    assert "**Partial**: 3 of 17 jobs are not done yet" in part
    assert "sensitivity/task=task1/param=cls_threshold/value=0.5" in part.split("## Jobs")[0]
    two = paper([*base, "workers=2"]).read_text()  # runs the sweep's 3, reuses the rest
    assert "Partial" not in two

    def section(text, title):
        return text.split(title, 1)[1].split("\n## ", 1)[0]
    for title in ("## Table 2", "## Table 3", "## Table 1", "## Success against the start distance"):
        assert section(part, title) == section(two, title), title  # the same numbers, the same runs
    assert "| 1.0 |" not in section(part, "## Threshold sensitivity") and "| 1.0 |" in section(two, "## Threshold sensitivity")
    for title in ("Table 1", "Table 2", "Table 3", "Figures 4 and 5", "Threshold sensitivity", "Look-up", "## Jobs",
                  "Tables 2-5 from the demo's own start", "Success against the start distance", "closed-loop probe"):
        assert title in two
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

    _fresh_store(monkeypatch, tmp_path / "b" / "mlruns", mlflow_template)
    pretrain(smoke_cfg(f"out={fake_dataset}"))
    one = paper([*base, "workers=1", f"paper.out={tmp_path / 'docs-b'}"]).read_text()
    err = capsys.readouterr().err
    reused = [line for line in err.splitlines() if line.startswith("paper: [") and "reused run" in line]
    # the demo-centred Table 2 at the chosen sigma is the start sweep's evaluation at that sigma: the same job
    assert " ran in " in err and reused and all(re.match(r"paper: \[\d+/17\] demo_main/", line) for line in reused)
    assert "%" in one and measured_part(one) == measured_part(two)


def test_a_plan_the_data_cannot_serve_stops_before_any_job(mlflow_store, fake_dataset, tmp_path):
    from mlflow.tracking import MlflowClient

    base = ["preset=smoke", f"out={fake_dataset}", f"paper.out={tmp_path / 'docs'}", "workers=1"]
    with pytest.raises(UserError, match=r"paper job table1/task=task1/dataset=subtask_local/demos=10/seed=0 needs 10 "
                                        r"target demo\(s\) of task1 but .* holds 2"):
        paper([*base, "paper.table1.demos=[0,1,10]"])
    with pytest.raises(UserError, match=r"has no version @pretrained-smoke: run `lit-switch pretrain preset=smoke"):
        paper(base)
    with pytest.raises(UserError, match=r"paper.cpus=0 paper.gpus=0: the Ray resources of each job are paper.cpus > 0"):
        paper([*base, "paper.cpus=0"])
    with pytest.raises(UserError, match=r"report=maybe is not a report mode: give report=true .* or report=partial"):
        paper([*base, "report=maybe"])
    assert not MlflowClient().search_runs([e.experiment_id for e in MlflowClient().search_experiments()])
