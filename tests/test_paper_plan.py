"""lit-switch paper's plan as a graph, without running a job: what each job needs, the order and
the processes the scheduler runs them in, waiting for other shards, the split into shards, and
the plan against the data (the smoke preset's fits its own)."""

from __future__ import annotations

import functools
import operator

import pytest

from lit_switch.config import load_config
from lit_switch.errors import UserError
from lit_switch.kitchen.tasks import TARGET_TASKS
from lit_switch.paper import jobs as J
from lit_switch.paper.checks import check_demos, held_demos
from lit_switch.paper.runner import Record
from lit_switch.paper.schedule import Later, run_plan
from lit_switch.paper.shards import in_shard, parse_shard, shard_of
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


def _job(name, *needs):
    """A job named ``t/id=<name>`` that needs the jobs named ``needs`` (short names)."""
    return J.Job("t", "evaluate", (f"x={name}",), {"id": name}, tuple(f"t/id={n}" for n in needs))


def _short(names):
    return {n.removeprefix("t/id=") for n in names}


def _recorder(log):
    def run(job):
        log.append(job.labels["id"])
        return Record(job, f"run-{job.labels['id']}", None, None, 1.0, False)
    return run


def test_one_worker_runs_the_earliest_ready_job_first_and_later_jobs_first_once_their_needs_are_done():
    log = []
    jobs = [_job("b", "a"), _job("a"), _job("c")]  # b is listed first but needs a
    later = Later(("t/id=d",), ("t/id=b",), lambda done: [_job("d", "b"), _job("e")])  # e: another shard's
    done = run_plan(jobs, _recorder(log), later=later)
    assert log == ["a", "b", "d", "c"] and _short(done) == {"a", "b", "c", "d"}  # d, once written, before c


def test_a_shard_waits_for_another_shards_job_and_gives_up_naming_it():
    log, polls = [], []
    theirs = _job("theirs")

    def find(job):
        polls.append(job.name)
        return Record(job, "their-run", None, None, 1.0, True) if len(polls) >= 2 else None

    known = {theirs.name: theirs}
    done = run_plan([_job("mine", "theirs")], _recorder(log), find=find, known=known, poll_s=0.01)
    assert log == ["mine"] and done[theirs.name].run_id == "their-run" and polls == [theirs.name] * 2
    with pytest.raises(UserError, match=r"waited .* for t/id=theirs of other shards: start shard=2/2, or raise "
                                        r"paper.wait_s"):
        run_plan([_job("mine", "theirs")], _recorder([]), find=lambda j: None, known=known,
                 poll_s=0.01, wait_s=0.05, wait_hint="start shard=2/2")


def test_job_processes_run_ready_jobs_side_by_side_and_raise_a_failed_one():
    # module-level callables, as a job process must receive them (pickled by reference)
    run = functools.partial(Record, run_id="r", result=None, episodes=None, wall_s=0.0, reused=False)
    jobs = [_job("a"), _job("b", "a"), _job("c"), _job("d", "b", "c")]
    done = run_plan(jobs, run, workers=2)
    assert _short(done) == {"a", "b", "c", "d"} and done["t/id=d"].job == jobs[3]
    with pytest.raises(RuntimeError, match="paper job t/id=a failed: TypeError"):
        run_plan([_job("a")], operator.itemgetter(0), workers=2)  # a Job is not subscriptable


def test_shards_split_every_job_once_and_stably():
    names = [j.name for j in plan(load_config(), seed=0)]
    two = [[n for n in names if in_shard(n, (i, 2))] for i in (1, 2)]
    assert sorted(two[0] + two[1]) == sorted(names) and all(two)
    assert all(in_shard(n, None) for n in names)
    assert shard_of("main/task=task1/run=0", 2) == shard_of("main/task=task1/run=0", 2)
    assert parse_shard("2/3") == (2, 3) and parse_shard(None) is None
    for bad in ("3/2", "0/2", "1", "a/b"):
        with pytest.raises(UserError, match="write shard=I/N"):
            parse_shard(bad)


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
                     "paper.poll_s=5"):
        assert job_key([*base, run_only], job, "w") == k, run_only
    assert job_key(base, job, "other world") != k
