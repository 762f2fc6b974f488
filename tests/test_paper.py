"""lit-switch paper: the job plan of every table, job keys, cells over seeds, subtask zones, and
one tiny end-to-end run (smoke models on the fake dataset) that writes results.md and figures
and, rerun, reuses every job instead of running it again."""

from __future__ import annotations

from collections import Counter
from types import SimpleNamespace

import pytest

from lit_switch.config import load_config
from lit_switch.paper import jobs as J
from lit_switch.paper.cells import cell
from lit_switch.paper.zones import skill_shares, zone_mask
from lit_switch.pipelines.paper import best_switch, paper, plan


def test_the_default_plan_has_every_table_once_and_distinct_keys():
    cfg = load_config()
    jobs = plan(cfg)
    by = Counter(j.group for j in jobs)
    assert by == {"main": 5, "frozen": 5, "table1": 6 + 3 + 9, "unseen": 3, "sensitivity": 2 * 11}
    assert len({j.key("w") for j in jobs}) == len(jobs)
    t1 = [j for j in jobs if j.group == "table1"]
    assert not any(j.labels.get("dataset") == "subtask_local" and j.labels.get("demos") == 1 for j in t1)  # = main's fist
    ten = next(j for j in t1 if j.labels.get("demos") == 10 and j.kind == "finetune")
    assert "finetune.skill_vae.epochs=50" in ten.overrides  # the same optimiser steps as one demo's 500 epochs
    assert sum(j.kind == "pretrain" for j in t1) == 3
    assert all("finetune_skills=false" in j.overrides for j in jobs if j.group == "frozen")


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
        "paper.sensitivity.cls_thresholds=[0.5]", "paper.agents=[replay,nn,gcbc,fist,switch_cls,switch_vae]")


def test_paper_writes_results_and_figures_and_a_rerun_reuses_every_job(mlflow_store, smoke_cfg, fake_dataset,
                                                                      tmp_path, capsys):
    from lit_switch.pipelines.pretrain import pretrain
    from lit_switch.registry.store import client

    pretrain(smoke_cfg(f"out={fake_dataset}"))
    base = ["preset=smoke", f"out={fake_dataset}", f"paper.out={tmp_path / 'docs'}", *TINY]
    doc = paper(base)
    text = doc.read_text()
    for title in ("Table 1", "Table 2", "Table 3", "Figures 4 and 5", "Threshold sensitivity", "Look-up", "## Jobs"):
        assert title in text
    assert (tmp_path / "docs" / "img" / "switching-task1.png").stat().st_size > 1000
    assert (tmp_path / "docs" / "img" / "success.png").is_file()
    err = capsys.readouterr().err
    assert "running" in err and "reused run" not in err
    runs = [line.split("`")[1] for line in text.splitlines() if line.startswith("| main/")]
    assert runs and client(smoke_cfg()).get_run(runs[0]).data.tags["paper.job"].startswith("main/")

    paper(base)  # everything finished: nothing runs again
    err = capsys.readouterr().err
    assert "running (" not in err and err.count("reused run") >= 5
