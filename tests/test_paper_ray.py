"""lit-switch paper's jobs as Ray tasks (``paper.cluster``).

Default run: the scheduling with fake jobs on a local Ray of 2 CPUs: needs before the jobs that
read them, the ``Later`` families, progress, the CPUs each job gets, failures, and a fake job
lost with its node (a two-node ``ray.cluster_utils.Cluster``) run again on the other.
Slow: real paper jobs (smoke models on the fake dataset) on a two-node cluster on this machine:
one node x 1 CPU and two nodes give the same measured part of results.md, and so does a run
whose second node is killed mid-plan, with no job registered twice.

Ray binds the machine's network address even when told 127.0.0.1, so every test that starts Ray
skips, saying why, unless this process's network namespace has only loopback (``.ci/run`` runs
the tests inside one). They share the group ``ray`` (``--dist loadgroup``; ``--dist loadfile``
keeps them together by file), so two clusters never run at once.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import pytest
from test_paper import TINY

from lit_switch.errors import UserError
from lit_switch.paper import jobs as J
from lit_switch.paper.cluster import NETNS, Later, Placement, Spec, loopback_only, run_plan, share
from lit_switch.paper.runner import Record

ray = pytest.importorskip("ray")

needs_netns = pytest.mark.skipif(
    not loopback_only(),
    reason="Ray binds the machine's network address: run the Ray tests in a namespace with only loopback up, "
           + NETNS.replace("CMD", "pytest ..."))
pytestmark = pytest.mark.xdist_group("ray")

# a node's death seen in about 2 s instead of Ray's default 30
FAST_NODE_DEATH = {"health_check_period_ms": 500, "health_check_failure_threshold": 4}

ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the fake jobs travel to the workers by value


def _job(name, *needs, **opts):
    """A fake job named ``t/id=<name>`` needing the jobs ``needs`` (short names); ``opts``: sleep, fail, ..."""
    return J.Job("t", "evaluate", (f"x={name}", *(f"{k}={v}" for k, v in opts.items())), {"id": name},
                 tuple(f"t/id={n}" for n in needs))


def _fake(spec: Spec, where: Placement) -> Record:
    """A fake job's body: sleeps, fails or counts its attempts as its overrides say; returns when and where."""
    t0 = time.time()
    count = J.option(spec.job, "count")
    if count:
        with open(count, "a") as fh:
            fh.write(f"{where.node_id}\n")
    time.sleep(float(J.option(spec.job, "sleep", "0")))
    meet = J.option(spec.job, "meet")  # "mine,theirs": leave my mark, then wait (at most 60 s) for the other's
    if meet:
        mine, theirs = meet.split(",")
        Path(mine).touch()
        deadline = time.time() + 60
        while not Path(theirs).exists() and time.time() < deadline:
            time.sleep(0.05)
        if not Path(theirs).exists():
            raise RuntimeError(f"{theirs} never appeared: the two jobs did not run side by side")
    fail = J.option(spec.job, "fail")
    for i in range(int(J.option(spec.job, "chatter", "0"))):  # what a job prints (Lightning, MLflow, its own lines)
        print(f"{spec.job.labels['id']} line {i}")
    if fail == "user":
        raise UserError("give x=1")
    if fail:
        raise ValueError("a bug")
    return Record(spec.job, f"run-{spec.job.labels['id']}",
                  {"start": t0, "end": time.time(), "node": where.node_id, "cpus": where.cpus}, None,
                  float(J.option(spec.job, "wall", "0")), False, resumed=J.option(spec.job, "resumed") == "1")


def _spec(job, cpus=1.0):
    return Spec(job, ("preset=smoke",), "w", cpus=cpus)


def _short(names):
    return {n.removeprefix("t/id=") for n in names}


def _skip_outside_netns():
    if not loopback_only():
        pytest.skip("Ray binds the machine's network address: run the Ray tests in a namespace with only loopback "
                    "up, " + NETNS.replace("CMD", "pytest ..."))


@pytest.fixture(scope="module")
def _shutdown_at_the_end():
    yield
    ray.shutdown()


@pytest.fixture
def local_ray(_shutdown_at_the_end):
    """A local Ray of 2 CPUs, started once for the tests of this file that use it."""
    _skip_outside_netns()
    if not ray.is_initialized():
        ray.init(address="local", num_cpus=2, include_dashboard=False, object_store_memory=80 * 2**20,
                 log_to_driver=False)


def test_a_job_sizes_its_processes_to_the_cpus_ray_gives_it():
    assert share(["preset=smoke"], 3) == ("workers=3", "evaluate.workers=3")
    assert share(["evaluate.workers=1"], 3) == ("workers=3",)  # the command line's own setting stays


def test_ray_that_cannot_start_or_join_is_one_line_with_the_fix(monkeypatch):
    import socket

    from lit_switch.paper.cluster import connect

    with socket.socket() as sock:  # a port nothing listens on
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    monkeypatch.setenv("RAY_ADDRESS", f"127.0.0.1:{port}")
    with pytest.raises(UserError, match=rf"^Ray could not join the cluster at RAY_ADDRESS=127.0.0.1:{port} "
                                        r"\(ConnectionRefusedError: .*\): is `ray start --head` running there"):
        connect(1)
    monkeypatch.delenv("RAY_ADDRESS")

    def refuse(**kwargs):
        raise RuntimeError("Failed to start the GCS server\nmore")
    monkeypatch.setattr(ray, "init", refuse)
    with pytest.raises(UserError, match=r"^Ray could not start a local cluster \(RuntimeError: Failed to start the GCS "
                                        r"server\)\. .* unshare -n sh -c 'ip link set lo up && exec make paper'"):
        connect(1)


@needs_netns
def test_jobs_start_after_their_needs_and_later_families_once_theirs_are_done(local_ray, tmp_path):
    log = []
    ma, mc = tmp_path / "a", tmp_path / "c"  # a and c each wait for the other: done only if side by side on 2 CPUs
    jobs = [_job("a", meet=f"{ma},{mc}"), _job("b", "a"), _job("c", meet=f"{mc},{ma}"), _job("d", "b", "c")]
    later = Later(("t/id=e",), ("t/id=b",),
                  lambda done: [_job("e", "b", seen=done["t/id=b"].run_id), _job("f")])  # f: not one of its names
    done = run_plan(jobs, _fake, _spec, later=[later], log=log.append)
    assert _short(done) == {"a", "b", "c", "d", "e"}
    r = {n.removeprefix("t/id="): rec.result for n, rec in done.items()}
    assert r["b"]["start"] >= r["a"]["end"] and r["e"]["start"] >= r["b"]["end"]
    assert r["d"]["start"] >= max(r["b"]["end"], r["c"]["end"])
    assert r["a"]["start"] < r["c"]["end"] and r["c"]["start"] < r["a"]["end"]  # a and c side by side on 2 CPUs
    assert "seen=run-b" in done["t/id=e"].job.overrides                         # made from b's record
    assert [re.match(r"paper: \[(\d+)/5\] t/id=\w: ran in", line)[1] for line in log] == ["1", "2", "3", "4", "5"]


@needs_netns
def test_a_stored_job_takes_no_task_and_one_whose_needs_still_run_is_not_looked_up(local_ray, tmp_path):
    count, log, asked = tmp_path / "ran", [], []
    jobs = [_job("a", count=count), _job("b", "a", count=count), _job("c", "b", count=count), _job("f", "c", count=count)]
    later = [Later(("t/id=e",), ("t/id=a",), lambda done: [_job("e", "a", count=count)]),
             Later(("t/id=g",), ("t/id=b",), lambda done: [_job("g", "b", count=count)])]

    def stored(job):
        asked.append(job.labels["id"])
        return Record(job, f"old-{job.labels['id']}", {}, None, 1.0, True) if job.labels["id"] in "abe" else None

    done = run_plan(jobs, _fake, _spec, later=later, log=log.append, stored=stored)
    assert _short(done) == set("abcefg") and {done[f"t/id={n}"].run_id for n in "abe"} == {"old-a", "old-b", "old-e"}
    assert len(count.read_text().splitlines()) == 3  # c, f and g ran; a, b and e took no task
    assert sorted(asked) == list("abceg")  # f needs c, which ran: its key reads what c registers, so it runs
    assert sum("reused run old-" in line for line in log) == 3 and all(
        re.match(r"paper: \[\d/6\] t/id=\w: (reused run old-\w|ran in)", line) for line in log)


@needs_netns
def test_a_resumed_jobs_wall_reaches_the_display_as_busy_time_in_no_ratio(local_ray):
    from lit_switch.paper.progress import Progress

    jobs = [_job("a", wall="30", resumed="1"), _job("b", wall="20")]
    p = Progress({"t/id=a": 60.0, "t/id=b": 10.0}, kinds={"t/id=a": "pretrain", "t/id=b": "evaluate"}, tty=False,
                 say=lambda _: None)
    run_plan(jobs, _fake, _spec, progress=p)
    assert p.resumed_s == 30.0 and p.measured == {("t", "evaluate"): [20.0, 10.0]}


@needs_netns
def test_a_job_declares_its_cpus_and_gets_them(local_ray):
    done = run_plan([_job("one"), _job("two")], _fake, lambda j: _spec(j, cpus=2 if j.labels["id"] == "two" else 1),
                    log=lambda line: None)
    assert done["t/id=one"].result["cpus"] == 1 and done["t/id=two"].result["cpus"] == 2


@needs_netns
def test_a_failed_job_is_raised_once_not_retried_and_a_user_error_stays_one(local_ray, tmp_path):
    count = tmp_path / "attempts"
    with pytest.raises(RuntimeError, match=r"paper job t/id=bad failed: ValueError: a bug \(rerun `lit-switch paper`"):
        run_plan([_job("bad", fail="bug", count=count), _job("after", "bad")], _fake, _spec, log=lambda line: None)
    assert len(count.read_text().splitlines()) == 1  # an error in the job: no retry
    with pytest.raises(UserError, match=r"^paper job t/id=u: give x=1$"):
        run_plan([_job("u", fail="user")], _fake, _spec, log=lambda line: None)
    with pytest.raises(RuntimeError, match=r"paper job t/id=b needs t/id=nobody, which no job before it makes"):
        run_plan([_job("b", "nobody")], _fake, _spec, log=lambda line: None)


@needs_netns
def test_a_jobs_output_goes_to_its_log_and_a_failed_job_shows_its_last_lines_and_the_logs_path(local_ray, tmp_path):
    def spec(job):
        return Spec(job, ("preset=smoke",), "w", logs=str(tmp_path / "logs"))

    lines: list[str] = []
    run_plan([_job("ok", chatter=3)], _fake, spec, log=lines.append)
    assert (tmp_path / "logs" / "t__id=ok.log").read_text() == "ok line 0\nok line 1\nok line 2\n"
    assert len(lines) == 1 and lines[0].startswith("paper: [1/1] t/id=ok: ran in ") and "line" not in lines[0]
    lines.clear()
    with pytest.raises(RuntimeError, match="paper job t/id=bad failed: ValueError: a bug"):
        run_plan([_job("bad", fail="bug", chatter=30)], _fake, spec, log=lines.append)
    log = tmp_path / "logs" / "t__id=bad.log"
    assert lines[0] == f"paper: job t/id=bad failed; its log: {log}"
    assert lines[1:21] == [f"  | bad line {i}" for i in range(10, 30)]  # its last 20 lines
    assert lines[-1].startswith("paper: stopped with 0 of 1 jobs done; run the same command again to resume")


@needs_netns
def test_a_job_lost_with_its_node_runs_again_on_another(tmp_path):
    import threading

    from ray.cluster_utils import Cluster

    ray.shutdown()  # the local one of the tests above
    cluster = Cluster(initialize_head=True, head_node_args={
        "num_cpus": 1, "include_dashboard": False, "object_store_memory": 80 * 2**20,
        "_system_config": FAST_NODE_DEATH})
    second = cluster.add_node(num_cpus=1, object_store_memory=80 * 2**20)
    try:
        ray.init(address=cluster.address, log_to_driver=False)
        cluster.wait_for_nodes()
        counts = {n: tmp_path / n for n in ("a", "b")}
        jobs = [_job("a", sleep=8, count=counts["a"]), _job("b", sleep=8, count=counts["b"])]  # long enough to be killed mid-job on a loaded machine
        lost = second.node_id

        def killer():  # once both jobs run, one of them on the second node
            deadline = time.time() + 60
            while time.time() < deadline:
                nodes = [p.read_text().split() for p in counts.values() if p.exists()]
                if len(nodes) == 2 and any(lost in n for n in nodes):
                    cluster.remove_node(second, allow_graceful=False)
                    return
                time.sleep(0.2)

        t = threading.Thread(target=killer)
        t.start()
        log = []
        done = run_plan(jobs, _fake, _spec, log=log.append)
        t.join()
        attempts = {n: p.read_text().split() for n, p in counts.items()}
        assert _short(done) == {"a", "b"} and len(log) == 2
        retried = [n for n, a in attempts.items() if len(a) == 2]
        assert len(retried) == 1 and attempts[retried[0]][0] == lost   # the job on the lost node ran twice,
        assert done[f"t/id={retried[0]}"].result["node"] != lost      # the second time on the head
    finally:
        ray.shutdown()
        cluster.shutdown()


# --- real paper jobs on a two-node cluster on this machine (slow) ---------------------------------

# a small subset of the plan at tiny budgets: the smoke grid's second pretraining, Tables 2/3 (2 runs),
# Table 1's 0-demo column, the probe and the transit probe, two start distances with their development-protocol
# twins, then the look-up and demo-centred tables (15 jobs; no variant rows); each job's env pool is sized by Ray
# (evaluate.workers left out)
SUBSET = (*(o for o in TINY if not o.startswith("evaluate.workers=")), "paper.table1.ideal=false",
          "paper.sensitivity.tasks=[]", "paper.variants=[]")
JOBS = 15
KEYED = JOBS - 2  # the pretraining keys its fits, not a run; the demo-centred Table 2 is the start job of its sigma


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "lit_switch.cli", *args]


def _env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("MLFLOW_")}  # each arm: its own paths.mlruns
    return {**env, "MLFLOW_DISABLE_TELEMETRY": "true", "PYTHONWARNINGS": "ignore", **extra}


@pytest.fixture(scope="module")
def pretrained_store(tmp_path_factory, fake_dataset):
    """A store with the smoke components pretrained on the fake dataset, copied for each arm (the
    same world, so the arms' keys and results are comparable; not timed)."""
    _skip_outside_netns()
    root = tmp_path_factory.mktemp("pretrained")
    done = subprocess.run(_cli("pretrain", "preset=smoke", f"out={fake_dataset}", "trainer.progress_bar=false",
                               "workers=1", f"paths.mlruns={root / 'mlruns'}"),
                          env=_env(), cwd=root, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    return root / "mlruns"


def _arm(store: Path, folder: Path, data: Path, nodes: int, kill: bool = False) -> dict:
    """``lit-switch paper`` (a subprocess, joining by RAY_ADDRESS) on a fresh Cluster of ``nodes``
    nodes x 1 CPU, on a copy of ``store``; ``kill``: the second node is killed while it runs a
    job, once it has finished one. Returns the results, the log and the node ids."""
    from ray.cluster_utils import Cluster

    from lit_switch.paper.document import measured_part

    folder.mkdir()
    shutil.copytree(store, folder / "mlruns")
    cluster = Cluster(initialize_head=True, head_node_args={
        "num_cpus": 1, "include_dashboard": False, "object_store_memory": 80 * 2**20,
        "_system_config": FAST_NODE_DEATH})
    added = [cluster.add_node(num_cpus=1, object_store_memory=80 * 2**20) for _ in range(nodes - 1)]
    log = folder / "paper.log"
    uri = f"sqlite:///{folder / 'mlruns' / 'mlflow.db'}"
    try:
        cluster.wait_for_nodes()
        args = ["preset=smoke", f"out={data}", "trainer.progress_bar=false", *SUBSET,
                f"paths.mlruns={folder / 'mlruns'}", f"paper.out={folder / 'docs'}"]
        with open(log, "w") as fh:
            proc = subprocess.Popen(_cli("paper", *args), env=_env(RAY_ADDRESS=cluster.address), cwd=folder,
                                    stdout=fh, stderr=subprocess.STDOUT)
        killed_at, lost = None, None
        try:
            deadline = time.time() + 1200
            while proc.poll() is None and time.time() < deadline:
                time.sleep(0.5)
                # mid-plan (a job done) the second node dies while a job runs there, seen twice 0.5 s apart
                if kill and killed_at is None and re.search(r"^paper: \[1/", log.read_text(), re.M):
                    busy = _running_on(added[0])
                    if lost in busy:
                        killed_at = len(re.findall(r"^paper: \[\d+/", log.read_text(), re.M))
                        cluster.remove_node(added[0], allow_graceful=False)
                    else:
                        lost = next((b for b in busy if not b.startswith("demo_main/")), None)  # no reused job
            rc = proc.wait(timeout=max(1.0, deadline - time.time()))
        finally:
            if proc.poll() is None:
                proc.kill()
        text = log.read_text()
        assert rc == 0, text[-4000:]
        return {"measured": measured_part((folder / "docs" / "results.md").read_text()), "log": text,
                "nodes": [cluster.head_node.node_id, *(n.node_id for n in added)], "killed_at": killed_at,
                "lost": lost, "uri": uri}
    finally:
        cluster.shutdown()


@pytest.fixture(scope="module")
def two_nodes(pretrained_store, fake_dataset, tmp_path_factory):
    """The undisturbed run on two nodes x 1 CPU, the baseline of both slow tests."""
    return _arm(pretrained_store, tmp_path_factory.mktemp("arms") / "two", fake_dataset, nodes=2)


def _running_on(node) -> list[str]:
    """The paper jobs running on a Cluster node now: its workers' process titles (``ray::<task name>``)."""
    raylet = str(node.all_processes["raylet"][0].process.pid)
    out = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            ppid = Path(f"/proc/{pid}/stat").read_text().rsplit(") ", 1)[1].split()[1]
            title = Path(f"/proc/{pid}/cmdline").read_text().split("\0")[0]
        except (OSError, IndexError):
            continue  # gone meanwhile
        if ppid == raylet and title.startswith("ray::") and "/" in title:
            out.append(title.removeprefix("ray::").strip())
    return out


def _paper_runs(uri: str, where: str = "") -> list:
    from mlflow.tracking import MlflowClient

    c = MlflowClient(uri)
    exps = [e.experiment_id for e in c.search_experiments() if e.name != "Default"]
    return c.search_runs(exps, where, max_results=5000)


@pytest.mark.slow
@needs_netns
def test_one_node_and_two_give_the_same_measured_part_and_every_run_records_its_node(
        two_nodes, pretrained_store, fake_dataset, tmp_path):
    one = _arm(pretrained_store, tmp_path / "one", fake_dataset, nodes=1)
    assert one["measured"] == two_nodes["measured"] and "%" in one["measured"]
    assert len(re.findall(rf"^paper: \[\d+/{JOBS}\] ", two_nodes["log"], re.M)) == JOBS
    keyed = [r for r in _paper_runs(two_nodes["uri"]) if "paper.key" in r.data.tags]
    assert len(keyed) == KEYED
    nodes = Counter(r.data.tags["ray.node_id"] for r in keyed)
    assert set(nodes) == set(two_nodes["nodes"])  # every job's run names its node; both nodes ran jobs


@pytest.mark.slow
@needs_netns
def test_a_node_killed_mid_plan_the_plan_completes_once_with_the_same_measured_part(
        two_nodes, pretrained_store, fake_dataset, tmp_path):
    from mlflow.tracking import MlflowClient

    hit = _arm(pretrained_store, tmp_path / "killed", fake_dataset, nodes=2, kill=True)
    assert hit["killed_at"] is not None and hit["killed_at"] < JOBS  # killed mid-plan
    assert hit["measured"] == two_nodes["measured"]
    runs = _paper_runs(hit["uri"])
    keys = Counter(r.data.tags["paper.key"] for r in runs if "paper.key" in r.data.tags)
    assert len(keys) == KEYED and set(keys.values()) == {1}  # every job registered once
    head = hit["nodes"][0][:8]
    assert re.search(rf"^paper: \[\d+/{JOBS}\] {re.escape(hit['lost'])}: ran in .* on node {head} ", hit["log"], re.M)
    assert not [r for r in runs if r.info.status != "FINISHED" and "paper.key" in r.data.tags]  # the lost run: untagged
    versions = Counter((v.name, v.tags.get("finetune_key"))
                       for v in MlflowClient(hit["uri"]).search_model_versions("", max_results=5000)
                       if "finetune_key" in v.tags)
    assert versions and set(versions.values()) == {1}  # no fine-tuned version registered twice
