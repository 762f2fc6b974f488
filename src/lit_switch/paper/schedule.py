"""Paper jobs in the order their inputs allow, in ``workers`` processes, waiting for other shards.

A job runs once every job it ``needs`` (``jobs.link``) is done: done here, or, for a need that
another shard runs (``shard=I/N``), found in the store by ``find``, polled every ``poll_s``;
``wait_s`` without progress is a UserError naming what is missing. ``Later`` makes jobs that
cannot be written down before their needs are done (the look-up jobs name the best Switch
variant of the main tables); once written down they go before every job still waiting, since
they complete tables whose other jobs are done (a run stopped early then has those whole).

With one worker the jobs run in this process, the ready job earliest in the plan first (which is
the plan's own order: it lists every job after its needs). With more, each of ``workers``
long-lived processes runs one job at a time, again the earliest ready job first; each pays the
imports once, not once per job. A failed job stops the others (SIGTERM: their runs are marked
FAILED and stay resumable; finished jobs are reused by the rerun) and is raised here; so is Ctrl-C.
"""

from __future__ import annotations

import multiprocessing as mp
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

from lit_switch.child_process import adopt, context, outcome, raise_failure, terminate
from lit_switch.errors import UserError
from lit_switch.paper.jobs import Job
from lit_switch.paper.runner import Record


@dataclass(frozen=True)
class Later:
    """Jobs made by ``make(done records)`` once ``needs`` are done; only those named ``names`` are kept."""

    names: tuple[str, ...]
    needs: tuple[str, ...]
    make: Callable[[dict[str, Record]], list[Job]]


def ready(pending: list[Job], done) -> list[Job]:
    """The jobs of ``pending`` whose needs are all in ``done``, in ``pending``'s order."""
    return [j for j in pending if all(n in done for n in j.needs)]


class Inline:
    """One job at a time in this process."""

    def __init__(self, run: Callable[[Job], Record]) -> None:
        self.run, self.results = run, []

    @property
    def free(self) -> int:
        return 0 if self.results else 1

    @property
    def busy(self) -> bool:
        return bool(self.results)

    def submit(self, job: Job) -> None:
        self.results.append((job, self.run(job)))

    def wait(self, timeout: float | None) -> list[tuple[Job, Record]]:
        out, self.results = self.results, []
        return out

    def close(self, failed: bool) -> None:
        pass


def _serve(ctx: dict, run: Callable[[Job], Record], conn) -> None:
    """A job process: run each job received on ``conn`` and send back its outcome, until None or EOF."""
    from lit_switch.signals import unwinding
    from lit_switch.terminal import configure, verbose

    adopt(ctx)
    configure(verbose())
    with unwinding():
        try:
            while (job := conn.recv()) is not None:
                conn.send(outcome(run, job))
        except (EOFError, OSError, KeyboardInterrupt):
            pass  # the parent went away or stopped us
        finally:
            conn.close()


class Pool:
    """``n`` job processes (forkserver), each running one job at a time."""

    def __init__(self, n: int, run: Callable[[Job], Record]) -> None:
        mpc = mp.get_context("forkserver")
        self.procs, self.idle, self.running = [], [], {}
        for _ in range(n):
            parent, child = mpc.Pipe()
            p = mpc.Process(target=_serve, args=(context(), run, child), daemon=False)
            p.start()
            child.close()
            self.procs.append(p)
            self.idle.append(parent)

    @property
    def free(self) -> int:
        return len(self.idle)

    @property
    def busy(self) -> bool:
        return bool(self.running)

    def submit(self, job: Job) -> None:
        conn = self.idle.pop(0)
        conn.send(job)
        self.running[conn] = job

    def wait(self, timeout: float | None) -> list[tuple[Job, Record]]:
        out = []
        for conn in mp.connection.wait(list(self.running), timeout):
            job = self.running.pop(conn)
            try:
                kind, payload = conn.recv()
            except EOFError:
                raise RuntimeError(f"the process running paper job {job.name} ended without a result: rerun "
                                   "`lit-switch paper` (finished jobs are reused)") from None
            if kind != "done":
                raise_failure(kind, payload, f"paper job {job.name}")
            self.idle.append(conn)
            out.append((job, payload))
        return out

    def close(self, failed: bool) -> None:
        if failed:
            terminate(self.procs)
        for conn in [*self.idle, *self.running]:
            try:
                conn.send(None)
            except OSError:
                pass
        for p in self.procs:
            p.join(timeout=60 if failed else None)


def run_plan(jobs: list[Job], run: Callable[[Job], Record], *, workers: int = 1,
             find: Callable[[Job], Record | None] | None = None, known: dict[str, Job] | None = None,
             later: Later | tuple[Later, ...] | list[Later] | None = None, poll_s: float = 30.0,
             wait_s: float = 86400.0, wait_hint: str = "run the shards that hold them") -> dict[str, Record]:
    """Run ``jobs`` (and ``later``'s: one ``Later`` or several); return every record by job name,
    those found in the store included.

    ``known``: every job of the whole plan by name, for the needs that ``jobs`` leave to other
    shards (looked up with ``find`` whenever a process is free, at most every ``poll_s``).
    """
    known = {**(known or {}), **{j.name: j for j in jobs}}
    laters = [x for x in (later if isinstance(later, (list, tuple)) else [later]) if x is not None and x.names]
    local = {j.name for j in jobs} | {n for x in laters for n in x.names}
    done: dict[str, Record] = {}
    pending = list(jobs)
    executor = Inline(run) if workers <= 1 else Pool(workers, run)
    total, started = len(jobs) + sum(len(x.names) for x in laters), 0
    progress = polled = time.monotonic() - poll_s
    failed = True
    try:
        while pending or executor.busy or laters:
            for x in [x for x in laters if all(n in done for n in x.needs)]:
                pending[:0] = [j for j in x.make(done) if j.name in x.names]  # first: they complete tables
                laters.remove(x)
            for job in ready(pending, done)[:executor.free]:
                pending.remove(job)
                started += 1
                print(f"paper: [{started}/{total}] {job.name}", file=sys.stderr)
                executor.submit(job)
            outside = sorted({n for j in [*pending, *laters] for n in j.needs
                              if n not in done and n not in local})
            if outside and executor.free and time.monotonic() - polled >= poll_s:
                if find is None:
                    raise RuntimeError(f"paper jobs need {', '.join(outside)}, which no job of this plan makes")
                polled = time.monotonic()
                for name in outside:
                    if (rec := find(known[name])) is not None:
                        print(f"paper: {name}: done by another shard (run {rec.run_id})", file=sys.stderr)
                        done[name], progress = rec, time.monotonic()
                if any(n in done for n in outside):
                    continue
            if executor.busy:
                for job, rec in executor.wait(poll_s if outside else None):
                    done[job.name], progress = rec, time.monotonic()
                continue
            if not outside:
                if pending or laters:
                    raise RuntimeError(f"paper jobs wait for each other: {', '.join(j.name for j in pending)}")
                continue
            if time.monotonic() - progress > wait_s:
                more = f" and {len(outside) - 3} more" if len(outside) > 3 else ""
                raise UserError(f"waited {wait_s / 60:.0f} min for {', '.join(outside[:3])}{more} of other shards: "
                                f"{wait_hint}, or raise paper.wait_s")
            time.sleep(max(0.0, poll_s - (time.monotonic() - polled)))
        failed = False
    finally:
        executor.close(failed)
    return done
