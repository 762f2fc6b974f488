"""lit-switch paper's plan as a graph, without running a job: what each job needs, the order the
plan lists them in, and the plan against the data (the smoke preset's fits its own). How the
jobs are scheduled (Ray tasks): tests/test_paper_ray.py."""

from __future__ import annotations

import pytest

from lit_switch.config import load_config
from lit_switch.errors import UserError
from lit_switch.kitchen.tasks import TARGET_TASKS
from lit_switch.paper import jobs as J
from lit_switch.paper.checks import check_demos, held_demos
from lit_switch.pipelines.paper import plan


def _by_name(jobs):
    return {j.name: j for j in jobs}


def test_each_job_needs_the_pretraining_and_the_fine_tuning_whose_models_it_reads():
    cfg = load_config()
    jobs = plan(cfg, seed=0)
    by = _by_name(jobs)
    assert len(by) == len(jobs)  # names are unique: they are what needs refer to
    assert by["frozen/task=task3/run=0"].needs == ("main/task=task3/run=0",)
    assert by["frozen/task=task3/run=1"].needs == ("pretrain/pretrain_seed=1", "main/task=task3/run=1")
    assert by["sensitivity/task=task4/param=cls_threshold/value=0.5"].needs == \
        ("sensitivity/task=task4/param=default/value=default",)  # the development protocol's own fine-tuning
    assert by["table1/task=task2/dataset=ideal/demos=0/run=0"].needs == ("table1/task=task2/dataset=ideal",)
    assert by["table1/task=task2/dataset=ideal/demos=10/run=1"].needs == ("table1/task=task2/dataset=ideal",)
    assert by["main/task=task1/run=1"].needs == ("pretrain/pretrain_seed=1",)
    for name in ("main/task=task1/run=0", "unseen/task=MW-BB-TB-SC/run=0", "table1/task=task1/dataset=ideal",
                 "table1/task=task1/dataset=subtask_local/demos=0/run=0",
                 "table1/task=task1/dataset=subtask_local/demos=10/run=1", "pretrain/pretrain_seed=1"):
        assert by[name].needs == (), name  # pretrained before `paper`, or fine-tunes itself
    seen = set()
    for j in jobs:  # the plan lists every job after what it needs: one process runs it in order
        assert set(j.needs) <= seen, j.name
        seen.add(j.name)
    lookups = [j for j in jobs if j.group == "lookup"]
    assert all(j.needs == (f"main/task={j.labels['task']}/run=0",) for j in lookups)
    assert "agents=[gcbc,fist,switch_vae]" in lookups[0].overrides  # the declared variant


def test_only_base_0_reads_the_default_pretraining():
    # base 0's first pretraining is make pretrain's @pretrained; a rerun base pretrains all of its
    # own, so `paper` does not ask for @pretrained there
    assert J.reads_default_pretraining(plan(load_config(), seed=0))
    rerun = plan(load_config(["paper.seed=1", "paper.heldout.count=0", "paper.table1.tasks=[]", "paper.unseen=[]",
                              "paper.sensitivity.tasks=[]", "paper.probe.trials=0", "paper.start.sigmas=[]"]), seed=0)
    assert rerun and not J.reads_default_pretraining(rerun)
    assert J.reads_default_pretraining([*rerun, J.Job("x", "evaluate", ("task=task1",), {})])


def test_the_demo_centred_main_table_reuses_the_start_job_of_its_sigma_and_waits_for_it():
    cfg = load_config()
    jobs = plan(cfg, seed=0)
    start = {j.key("w") for j in jobs if j.group == "start"}
    for sigma in cfg.paper.start.sigmas:
        demo = J.demo_table_jobs(cfg.paper, float(sigma), 0)
        mains = [j for j in demo if j.group == "demo_main"]
        assert mains and all(j.key("w") in start for j in mains)  # the same run, found by key
        assert not any(j.key("w") in start for j in demo if j.group == "demo_frozen")
    from lit_switch.pipelines.paper import later_jobs
    (names, needs, _), = [x for x in later_jobs(cfg, jobs, seed=0) if x[0] == J.demo_table_names(cfg.paper, 0)]
    # queued only once every start job is done: else one could run beside its twin
    assert {j.name for j in jobs if j.group == "start"} <= set(needs)


def test_needs_are_not_part_of_a_job_key():
    a = J.Job("frozen", "evaluate", ("task=task1", "demos=1", "seed=0"), {"task": "task1"})
    assert J.link([a])[0].key("w") == a.key("w")
    assert J.option(a, "demos") == "1" and J.option(a, "dataset", "subtask_local") == "subtask_local"


def test_a_development_job_that_reads_more_demos_than_the_split_holds_stops_the_plan():
    smoke = load_config(["preset=smoke"])
    held = {t: int(smoke.data.targets.demos) for t in TARGET_TASKS}  # what `data generate preset=smoke` writes
    check_demos(plan(smoke, seed=0), held, "data/smoke")
    check_demos(plan(load_config(), seed=0), held, "data/smoke")  # the test protocol records its demos on demand
    late = J.Job("x", "finetune", ("task=task1", "demos=1", "demo_index=2", "protocol=development"), {"task": "task1"})
    with pytest.raises(UserError, match=r"paper job x/task=task1 needs 3 target demo\(s\) of task1 but data/smoke "
                                        r"holds 2: lower the demos it reads"):
        check_demos([late], held, "data/smoke")
    check_demos([J.Job("x", "finetune", ("task=task1", "demos=1", "demo_index=2", "protocol=test"), {"task": "task1"})],
                held, "data/smoke")
    manifest = {"splits": {"play": {"episodes": 12}, "targets-task1": {"episodes": 2}}}
    assert held_demos(manifest) == {"task1": 2} and held_demos(None) == {}


def test_a_job_key_follows_the_settings_that_change_its_result_and_not_how_it_runs(mlflow_store):
    from lit_switch.paper.runner import job_key

    job = J.Job("main", "finetune", ("task=task1", "demos=1", "seed=0"))
    base = ["preset=smoke"]
    k = job_key(base, job, "w")
    # a changed default (here given on the command line) is another result: not reused
    assert job_key([*base, "finetune.skill_vae.demo_share=1.0"], job, "w") != k
    assert job_key([*base, "evaluate.max_steps=100"], job, "w") != k
    # how it runs and where the report goes are not
    for run_only in ("workers=2", "evaluate.workers=1", "trainer.progress_bar=true", "paper.out=/tmp/x",
                     "paper.cpus=2", "paper.logs=/tmp/logs", "pool=true"):
        assert job_key([*base, run_only], job, "w") == k, run_only
    # a key added later counts only away from the default that reproduces the runs stored before it
    from lit_switch.paper.runner import COMPAT, settings_digest

    cfg = load_config(base)
    assert COMPAT["probe.mode"] == cfg.probe.mode == "subtasks"
    from omegaconf import OmegaConf

    older = OmegaConf.to_container(cfg)
    del older["probe"]["mode"]
    assert settings_digest(cfg, "c") == settings_digest(OmegaConf.create(older), "c")
    assert job_key([*base, "probe.mode=transits"], job, "w") != k
    assert job_key(base, job, "other world") != k
