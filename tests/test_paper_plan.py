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
    jobs = plan(cfg)
    by = _by_name(jobs)
    assert len(by) == len(jobs)  # names are unique: they are what needs refer to
    assert by["frozen/task=task3/seed=0"].needs == ("main/task=task3/seed=0",)
    assert by["sensitivity/task=task4/param=cls_threshold/value=0.5"].needs == ("main/task=task4/seed=0",)
    assert by["table1/task=task2/dataset=ideal/demos=0/seed=0"].needs == ("table1/task=task2/dataset=ideal",)
    assert by["table1/task=task2/dataset=ideal/demos=10/seed=0"].needs == ("table1/task=task2/dataset=ideal",)
    for name in ("main/task=task1/seed=0", "unseen/task=MW-BB-TB-SC/seed=0", "table1/task=task1/dataset=ideal",
                 "table1/task=task1/dataset=subtask_local/demos=0/seed=0",
                 "table1/task=task1/dataset=subtask_local/demos=10/seed=0"):
        assert by[name].needs == (), name  # pretrained before `paper`, or fine-tunes itself
    seen = set()
    for j in jobs:  # the plan lists every job after what it needs: one process runs it in order
        assert set(j.needs) <= seen, j.name
        seen.add(j.name)
    lookups = J.lookup_jobs(cfg.paper, cfg, "switch_vae")
    assert [j.name for j in lookups] == J.lookup_names(cfg.paper, cfg)
    assert all(set(j.needs) == {n for n in by if n.startswith("main/")} for j in lookups)
    assert "agents=[gcbc,fist,switch_vae]" in lookups[0].overrides


def test_the_demo_centred_main_table_reuses_the_start_job_of_its_sigma_and_waits_for_it():
    cfg = load_config()
    jobs = plan(cfg)
    start = {j.key("w") for j in jobs if j.group == "start"}
    for sigma in cfg.paper.start.sigmas:
        demo = J.demo_table_jobs(cfg.paper, float(sigma))
        mains = [j for j in demo if j.group == "demo_main"]
        assert mains and all(j.key("w") in start for j in mains)  # the same run, found by key
        assert not any(j.key("w") in start for j in demo if j.group == "demo_frozen")
    from lit_switch.pipelines.paper import later_jobs
    (names, needs, _), = [x for x in later_jobs(cfg, jobs) if x[0] == J.demo_table_names(cfg.paper)]
    # queued only once every start job is done: else one could run beside its twin
    assert {j.name for j in jobs if j.group == "start"} <= set(needs)


def test_needs_are_not_part_of_a_job_key():
    a = J.Job("frozen", "evaluate", ("task=task1", "demos=1", "seed=0"), {"task": "task1"})
    assert J.link([a])[0].key("w") == a.key("w")
    assert J.option(a, "demos") == "1" and J.option(a, "dataset", "subtask_local") == "subtask_local"


def test_the_smoke_plan_fits_the_smoke_data_and_the_default_plan_does_not():
    smoke = load_config(["preset=smoke"])
    held = {t: int(smoke.data.targets.demos) for t in TARGET_TASKS}  # what `data generate preset=smoke` writes
    check_demos(plan(smoke), held, "data/smoke")
    with pytest.raises(UserError, match=r"paper job table1/task=task1/dataset=subtask_local/demos=10/seed=0 needs 10 "
                                        r"target demo\(s\) of task1 but data/smoke holds 2: lower paper.table1.demos"):
        check_demos(plan(load_config()), held, "data/smoke")
    manifest = {"splits": {"play": {"episodes": 12}, "targets-task1": {"episodes": 2}}}
    assert held_demos(manifest) == {"task1": 2} and held_demos(None) == {}


def test_a_job_key_follows_the_settings_that_change_its_result_and_not_how_it_runs():
    from lit_switch.paper.runner import job_key

    job = J.Job("main", "finetune", ("task=task1", "demos=1", "seed=0"))
    base = ["preset=smoke"]
    k = job_key(base, job, "w")
    # a changed default (here given on the command line) is another result: not reused
    assert job_key([*base, "finetune.skill_vae.demo_share=1.0"], job, "w") != k
    assert job_key([*base, "evaluate.max_steps=100"], job, "w") != k
    # how it runs and where the report goes are not
    for run_only in ("workers=2", "evaluate.workers=1", "trainer.progress_bar=true", "paper.out=/tmp/x",
                     "paper.cpus=2"):
        assert job_key([*base, run_only], job, "w") == k, run_only
    assert job_key(base, job, "other world") != k
