"""Paper jobs as Ray tasks: each declares its CPUs, its needs come in as object refs.

A job runs as one Ray task once every job it ``needs`` (``jobs.link``) is done: the driver
passes the needed jobs' object refs as the task's arguments, so Ray holds the task back until
they are ready and runs it on any node with the CPUs (and GPUs) it declares. ``Later`` makes
jobs that cannot be written down before their needs are done (the look-up jobs name the best
Switch variant of the main tables; the demo-centred tables the chosen sigma): the driver submits
them once ``ray.wait`` has seen their needs finish. Progress is printed as each task ends.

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

import os
import socket
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from lit_switch.errors import UserError
from lit_switch.paper.jobs import Job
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
    """A paper job on a node: ``runner.run_job`` with its share of the CPUs, its run tagged with the node."""
    return run_job(list(spec.base), spec.job, spec.world, stages, extra=share(spec.base, where.cpus),
                   tags={"ray.node_id": where.node_id})


def _task(run: Callable[[Spec, Placement], Record], spec: Spec, *needs) -> tuple[Record, str]:
    """The Ray task's body (``needs``: the needed jobs' results, here only to order the tasks)."""
    import ray

    ctx = ray.get_runtime_context()
    cpus = int(ctx.get_assigned_resources().get("CPU", spec.cpus))
    return run(spec, Placement(ctx.get_node_id(), max(1, cpus))), ctx.get_node_id()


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
            ray.init(address=address)
            return False
        ray.init(address="local", num_cpus=cpus, include_dashboard=False)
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


def run_plan(jobs: Sequence[Job], run: Callable[[Spec, Placement], Record], spec: Callable[[Job], Spec], *,
             later: Sequence[Later] = (), retries: int = RETRIES, log=None) -> dict[str, Record]:
    """Run ``jobs`` and ``later``'s on the connected Ray cluster; every record by job name.

    ``run(spec, placement)``: a job's body on its node (a module-level function, or a partial of
    one: Ray ships it by reference); ``spec(job)``: its ``Spec``. ``log``: one line per event
    (default: stderr). Jobs must list their needs before themselves (``plan`` does).
    """
    import ray

    say = log or (lambda line: print(line, file=sys.stderr, flush=True))
    env = {k: os.environ[k] for k in SHARED_ENV if k in os.environ}
    options = {"max_retries": retries, "retry_exceptions": False, **({"runtime_env": {"env_vars": env}} if env else {})}
    remote = ray.remote(_task)
    body = ray.put(run)
    refs: dict[str, ray.ObjectRef] = {}
    names: dict[ray.ObjectRef, str] = {}
    laters = [x for x in later if x.names]
    total = len(jobs) + sum(len(x.names) for x in laters)

    def submit(job: Job) -> None:
        missing = [n for n in job.needs if n not in refs]
        if missing:
            raise RuntimeError(f"paper job {job.name} needs {', '.join(missing)}, which no job before it makes")
        s = spec(job)
        ref = remote.options(num_cpus=s.cpus, num_gpus=s.gpus, name=job.name, **options).remote(
            body, s, *(refs[n] for n in job.needs))
        refs[job.name], names[ref] = ref, job.name

    for job in jobs:
        submit(job)
    done: dict[str, Record] = {}
    pending = list(refs.values())
    try:
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                name = names[ref]
                try:
                    rec, node = ray.get(ref)
                except ray.exceptions.RayError as e:  # the job's own error (RayTaskError) or Ray's
                    _raise(name, e)
                done[name] = rec
                say(f"paper: [{len(done)}/{total}] {name}: {_how(rec, node)}")
            for x in [x for x in laters if all(n in done for n in x.needs)]:
                laters.remove(x)
                for job in x.make(done):
                    if job.name in x.names:
                        submit(job)
                        pending.append(refs[job.name])
        if laters:
            waiting = sorted({n for x in laters for n in x.needs if n not in done})
            raise RuntimeError(f"paper jobs wait for {', '.join(waiting)}, which no job of this plan makes")
    except BaseException:
        for ref in pending:
            ray.cancel(ref)  # a running job gets KeyboardInterrupt: its run is marked FAILED
        raise
    return done
