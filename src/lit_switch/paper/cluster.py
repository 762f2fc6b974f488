"""Paper jobs as Ray tasks: each declares its CPUs, its needs come in as object refs.

A job runs as one Ray task once every job it ``needs`` (``jobs.link``) is done: the driver
passes the needed jobs' object refs as the task's arguments, so Ray holds the task back until
they are ready and runs it on any node with the CPUs (and GPUs) it declares. ``Later`` makes
jobs that cannot be written down before their needs are done (the look-up jobs name the best
Switch variant of the main tables; the demo-centred tables the chosen sigma): the driver submits
them once ``ray.wait`` has seen their needs finish. The driver's display (``paper.progress``) is
updated as each task starts and ends; each task's own output goes to its log file (``paper.joblog``).

What travels to a node is a ``Spec`` (the job, the user's overrides, the world its key hashes,
its resources): the node loads its own config from the project's YAML files, as the driver does.
A task lost with its node (a worker or raylet killed, a machine gone) is run again on another
(Ray's task retries, ``RETRIES``); a job that raises is not retried: the driver cancels the
others and raises it (their runs are marked FAILED and the finished jobs are reused by the rerun,
``paper.runner``). A retried job that had finished before its node died finds its tagged run and
reuses it, so nothing is registered twice.

With no cluster named, ``connect`` starts a local one (``ray.init``) with the CPUs ``workers``
gives; ``RAY_ADDRESS`` (``ray start --head`` on one machine, ``ray start --address=...`` on the
others) joins a running one. Ray binds the machine's network address even when told 127.0.0.1:
where that must not happen, run inside a network namespace with only loopback up
(``loopback_only``).
"""

from __future__ import annotations

import contextlib
import logging
import os
import socket
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from lit_switch.errors import UserError
from lit_switch.paper.jobs import Job
from lit_switch.paper.progress import Progress
from lit_switch.paper.runner import Record, Stages, run_job

RETRIES = 3  # runs of a task lost with its node (not of a job that raised)
SHARED_ENV = ("MLFLOW_TRACKING_URI", "MLFLOW_REGISTRY_URI")  # the driver's store, for every node
NETNS = "unshare -n sh -c 'ip link set lo up && exec CMD'"


@dataclass(frozen=True)
class Spec:
    """What a node needs to run a job: the job, the user's overrides it runs on top of, the
    world its key hashes (``runner.world_fingerprint``), and the CPUs and GPUs it asks Ray for."""

    job: Job
    base: tuple[str, ...]
    world: str
    cpus: float = 1.0
    gpus: float = 0.0
    logs: str = ""  # the folder of the jobs' log files (``paper.joblog``), relative to the project root; "" = none
    notify: object = None  # a Ray queue the task puts its job's name on when it starts (the driver's display)


@dataclass(frozen=True)
class Placement:
    """Where Ray ran a task: the node's id and the whole CPUs it was given (at least one)."""

    node_id: str
    cpus: int


@dataclass(frozen=True)
class Later:
    """Jobs made by ``make(done records)`` once ``needs`` are done; only those named ``names`` are kept."""

    names: tuple[str, ...]
    needs: tuple[str, ...]
    make: Callable[[dict[str, Record]], list[Job]]


def share(base: Sequence[str], cpus: int) -> tuple[str, ...]:
    """Overrides sizing a job's own processes to the ``cpus`` Ray gave it: its env processes
    (``evaluate.workers``, unless the command line sets it) and a pretraining's side-by-side fits
    (``workers``). Neither changes a result, so neither is in a key."""
    mine = {o.partition("=")[0].strip() for o in base}
    return (f"workers={cpus}", *(() if "evaluate.workers" in mine else (f"evaluate.workers={cpus}",)))


def run_spec(spec: Spec, where: Placement, stages: Stages) -> Record:
    """A paper job on a node: ``runner.run_job`` with its share of the CPUs, its run tagged with the node,
    quiet as the CLI is; with ``spec.logs`` (the task writes into the job's log file, ``_task``) that
    file is logged to the job's MLflow run as well (``logs/``)."""
    from lit_switch.terminal import configure, verbose

    configure(verbose())  # a Ray worker is a fresh process: the CLI's quieting is not in it yet
    rec = run_job(list(spec.base), spec.job, spec.world, stages, extra=share(spec.base, where.cpus),
                  tags={"ray.node_id": where.node_id})
    if spec.logs and rec.run_id and not rec.reused:
        from lit_switch.config import load_config, project_root
        from lit_switch.paper.joblog import log_path
        from lit_switch.registry.store import client

        for stream in (sys.stdout, sys.stderr):
            stream.flush()
        with contextlib.suppress(Exception):  # the log is a convenience: a store that refuses it fails no job
            client(load_config(list(spec.base))).log_artifact(
                rec.run_id, str(log_path(project_root() / spec.logs, spec.job.name)), "logs")
    return rec


def _task(run: Callable[[Spec, Placement], Record], spec: Spec, *needs) -> tuple[Record, str]:
    """The Ray task's body (``needs``: the needed jobs' results, here only to order the tasks). With
    ``spec.logs`` everything the job writes goes to its own log file (``paper.joblog``), and a job
    that raises carries that file's path and last lines to the driver (``paper_log`` on the exception)."""
    import ray

    ctx = ray.get_runtime_context()
    if spec.notify is not None:
        with contextlib.suppress(Exception):  # the display's, never the job's concern
            spec.notify.put_nowait(spec.job.name)
    where = Placement(ctx.get_node_id(), max(1, int(ctx.get_assigned_resources().get("CPU", spec.cpus))))
    if not spec.logs:
        return run(spec, where), ctx.get_node_id()
    from lit_switch.config import project_root
    from lit_switch.paper.joblog import TAIL, captured, log_path, tail

    path = log_path(project_root() / spec.logs, spec.job.name)
    try:
        with captured(path):
            return run(spec, where), ctx.get_node_id()
    except BaseException as e:
        with contextlib.suppress(Exception):
            e.paper_log = (str(path), tail(path, TAIL))
        raise


def loopback_only() -> bool:
    """True when this process's network namespace has no interface but loopback."""
    return all(name == "lo" for _, name in socket.if_nameindex())


def connect(cpus: int) -> bool:
    """Join the cluster at ``RAY_ADDRESS``, or start a local one of ``cpus`` CPUs (dashboard off);
    nothing if this process is connected already. True when started here (``ray.shutdown`` after).
    A UserError with the fix when Ray cannot start or join."""
    import ray

    if ray.is_initialized():
        return False
    address = os.environ.get("RAY_ADDRESS")
    try:
        if address:
            _reachable(address)  # ray.init retries an address that does not answer for minutes
            ray.init(address=address, log_to_driver=False, logging_level=logging.ERROR)
            return False
        ray.init(address="local", num_cpus=cpus, include_dashboard=False, log_to_driver=False,
                 logging_level=logging.ERROR)  # the workers' output goes to the jobs' log files
        return True
    except Exception as e:  # noqa: BLE001 - Ray raises several kinds; each gets the same hint
        why = f"{type(e).__name__}: {str(e).strip().splitlines()[0] if str(e).strip() else ''}"
        if address:
            raise UserError(f"Ray could not join the cluster at RAY_ADDRESS={address} ({why}): is `ray start --head` "
                            "running there and reachable? (docs/registry.md), or unset RAY_ADDRESS for a local "
                            "one") from e
        raise UserError(f"Ray could not start a local cluster ({why}). Ray binds this machine's network address: "
                        "where that fails or is not allowed, run in a namespace with only loopback up, "
                        f"{NETNS.replace('CMD', 'make paper')} (as root), or start one with `ray start --head` "
                        "and set RAY_ADDRESS (docs/registry.md)") from e


def _reachable(address: str, timeout_s: float = 5.0) -> None:
    """OSError unless ``host:port`` (a head's GCS, as ``ray start --head`` prints it) takes a connection;
    other forms (``auto``, ``ray://...``) are left to Ray."""
    host, sep, port = address.rpartition(":")
    if sep and port.isdigit() and "/" not in host:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout_s).close()


def layout() -> str:
    """The cluster in a few words: its alive nodes and CPUs."""
    import ray

    nodes = [n for n in ray.nodes() if n.get("Alive")]
    cpus = sum(n.get("Resources", {}).get("CPU", 0) for n in nodes)
    return f"{len(nodes)} Ray node(s), {cpus:g} CPU(s)"


def _how(rec: Record, node: str) -> str:
    if rec.reused:
        return f"reused run {rec.run_id}"
    return f"ran in {rec.wall_s:.1f} s on node {node[:8]} (run {rec.run_id})"


def _raise(name: str, err: BaseException) -> None:
    """A failed task's error as the CLI reports it: a UserError stays one (exit 2)."""
    import ray

    cause = err.cause if isinstance(err, ray.exceptions.RayTaskError) else None
    if isinstance(cause, UserError):
        raise UserError(f"paper job {name}: {cause}") from err
    if isinstance(cause, KeyboardInterrupt):
        raise KeyboardInterrupt from err
    what = type(cause).__name__ if cause is not None else type(err).__name__
    first = str(cause if cause is not None else err).strip().splitlines()
    raise RuntimeError(f"paper job {name} failed: {what}: {first[-1] if first else ''} (rerun `lit-switch paper`: "
                       "finished jobs are reused)") from err


def _log_of(name: str, err: BaseException, spec: Spec | None) -> tuple[str | None, list[str]]:
    """A failed job's log path and last lines: carried on its exception from the node, else read here."""
    import ray

    from lit_switch.paper.joblog import log_path, tail

    cause = err.cause if isinstance(err, ray.exceptions.RayTaskError) else err
    got = getattr(cause, "paper_log", None)
    if got:
        return got[0], list(got[1])
    if spec is None or not spec.logs:
        return None, []
    from lit_switch.config import project_root

    path = log_path(project_root() / spec.logs, name)
    return (str(path), tail(path)) if path.is_file() else (None, [])


def _queue():
    """A Ray queue on the driver's node that running tasks name themselves on (None where Ray has none)."""
    try:
        import ray
        from ray.util.queue import Queue
        from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

        here = NodeAffinitySchedulingStrategy(ray.get_runtime_context().get_node_id(), soft=True)
        return Queue(actor_options={"num_cpus": 0, "scheduling_strategy": here})
    except Exception:  # noqa: BLE001 - the display does without it
        return None


def _started(queue, progress: Progress) -> None:
    if queue is None:
        return
    with contextlib.suppress(Exception):
        while not queue.empty():
            progress.start(queue.get_nowait())


def run_plan(jobs: Sequence[Job], run: Callable[[Spec, Placement], Record], spec: Callable[[Job], Spec], *,
             later: Sequence[Later] = (), retries: int = RETRIES, log=None, progress: Progress | None = None,
             later_estimate: float = 1.0, stored: Callable[[Job], Record | None] | None = None) -> dict[str, Record]:
    """Run ``jobs`` and ``later``'s on the connected Ray cluster; every record by job name.

    ``run(spec, placement)``: a job's body on its node (a module-level function, or a partial of
    one: Ray ships it by reference); ``spec(job)``: its ``Spec``. ``progress``: the display
    (``paper.progress``; default: one line per event, each job weighing the same, to ``log`` or
    stderr); ``later_estimate``: the weight of a job ``later`` writes down. Jobs must list their
    needs before themselves (``plan`` does). ``stored(job)``: the job's record where the store
    already holds it, else None (``runner.find_record``); asked here, on the driver, for each job
    whose needs are all done, so a rerun's finished jobs take no Ray task and no worker, and the
    display's ETA weighs only the jobs that will run.
    """
    import dataclasses

    import ray

    laters = [x for x in later if x.names]
    if progress is None:
        progress = Progress({**{j.name: 1.0 for j in jobs}, **{n: 1.0 for x in laters for n in x.names}},
                            tty=False, say=log)
    env = {k: os.environ[k] for k in SHARED_ENV if k in os.environ}
    options = {"max_retries": retries, "retry_exceptions": False, **({"runtime_env": {"env_vars": env}} if env else {})}
    remote = ray.remote(_task)
    body = ray.put(run)
    refs: dict[str, ray.ObjectRef] = {}
    names: dict[ray.ObjectRef, str] = {}
    specs: dict[str, Spec] = {}
    queue = _queue()
    done: dict[str, Record] = {}
    pending: list = []

    def submit(job: Job) -> None:
        missing = [n for n in job.needs if n not in refs]
        if missing:
            raise RuntimeError(f"paper job {job.name} needs {', '.join(missing)}, which no job before it makes")
        rec = stored(job) if stored is not None and all(n in done for n in job.needs) else None
        if rec is not None:  # already in the store: its record, as the job would return it, for those that need it
            refs[job.name], done[job.name] = ray.put((rec, "")), rec
            progress.finish(job.name, _how(rec, ""), True, wall_s=rec.wall_s)
            return
        s = spec(job)
        s = dataclasses.replace(s, notify=queue) if queue is not None else s
        ref = remote.options(num_cpus=s.cpus, num_gpus=s.gpus, name=job.name, **options).remote(
            body, s, *(refs[n] for n in job.needs))
        refs[job.name], names[ref], specs[job.name] = ref, job.name, s
        pending.append(ref)

    def release_later() -> None:
        """Write down (and submit) the jobs of each ``later`` whose needs are all done."""
        for x in [x for x in laters if all(n in done for n in x.needs)]:
            laters.remove(x)
            for job in x.make(done):
                if job.name in x.names:
                    progress.add(job.name, later_estimate, job.kind)
                    submit(job)

    try:
        for job in jobs:
            submit(job)
        release_later()
        while pending:
            ready, pending[:] = ray.wait(pending, num_returns=1, timeout=1.0)
            _started(queue, progress)
            progress.tick()
            for ref in ready:
                name = names[ref]
                try:
                    rec, node = ray.get(ref)
                except ray.exceptions.RayError as e:  # the job's own error (RayTaskError) or Ray's
                    progress.fail(name, *_log_of(name, e, specs.get(name)))
                    _raise(name, e)
                done[name] = rec
                progress.finish(name, _how(rec, node), rec.reused, wall_s=rec.wall_s, resumed=rec.resumed)
            release_later()
        if laters:
            waiting = sorted({n for x in laters for n in x.needs if n not in done})
            raise RuntimeError(f"paper jobs wait for {', '.join(waiting)}, which no job of this plan makes")
    except BaseException:
        for ref in pending:
            ray.cancel(ref)  # a running job gets KeyboardInterrupt: its run is marked FAILED
        progress.close()
        progress.write(f"paper: stopped with {len(done)} of {len(progress.est)} jobs done; run the same command "
                       "again to resume (every finished job is reused)")
        raise
    progress.close()
    return done
