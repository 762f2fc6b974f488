"""The driver's view of a plan: one progress display, weighted by each job's estimated cost, with an ETA.

Each job weighs its estimate (``paper.cost``: core-seconds). The ETA is the work still to do over
the workers: each job not done costs its estimate times the measured-to-estimated ratio of the
jobs of its group and kind that ran (Table 1's group holds pretrainings, fine-tunings and
evaluations; with none yet: the ratio of its kind's jobs, then of every job that ran), a running
job what of that it has not yet used, and the workers are the job-seconds measured so far over
the time since the first job started (the driver's store look-ups before it do not count), at
most the most jobs seen running at once. A job resumed from its checkpoint (an interrupted
pretraining) counts toward the workers but not toward any ratio: its wall is only the part run
now. So it carries the host's speed, its load and the number of workers, and a group
that runs slower or faster than its estimate (the smoke plan's fine-tunings at 4.4x, a full
plan's pretraining at 1.7x against its evaluations at 0.9x) weighs only its own jobs. It is shown
from the first job that ran.

On a terminal (``tty``) one tqdm bar redraws in place: jobs done, elapsed, ETA and the jobs
running now. Anywhere else (CI, a file, ``nohup``) it prints one line per finished job,
``paper: [k/N] NAME: ran in ... ; P% of the estimate, ETA M min`` (the form the tests and
``docs/`` read), and every ``heartbeat_s`` a short line with what is running. A failed job prints
the last lines of its log and the log's path; ``close`` prints the summary.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

from lit_switch.paper.joblog import TAIL


def group_of(name: str) -> str:
    """A job's group: its name up to the first ``/`` (``main/task=task1/run=0`` -> ``main``)."""
    return name.partition("/")[0]


def _minutes(s: float) -> str:
    return f"{s / 60:.1f} min"


class Progress:
    """``estimates``: job name -> estimated core-seconds (every job of the plan, the later ones included);
    ``kinds``: job name -> its kind (pretrain, finetune, evaluate, probe), where known."""

    def __init__(self, estimates: dict[str, float], *, kinds: dict[str, str] | None = None, tty: bool | None = None,
                 say: Callable[[str], None] | None = None, heartbeat_s: float = 300.0,
                 clock: Callable[[], float] = time.monotonic, stream=None):
        self.stream = stream or sys.stderr
        self.tty = bool(self.stream.isatty()) if tty is None else tty
        self.say = say or (lambda line: print(line, file=self.stream, flush=True))
        self.est, self.clock, self.heartbeat_s = dict(estimates), clock, float(heartbeat_s)
        self.kinds = dict(kinds or {})
        self.total = max(sum(self.est.values()), 1e-9)
        self.t0 = self.last_beat = clock()
        self.done: dict[str, bool] = {}  # name -> reused
        self.running: dict[str, float] = {}
        self.done_est = 0.0
        self.first_run: float | None = None
        self.first_start: float | None = None  # the workers are measured from here, not from the store look-ups before
        self.peak = 0  # the most jobs seen running at once: the workers cannot be more
        self.measured: dict[tuple, list[float]] = {}  # (group, kind) -> [job-seconds, estimated seconds] of its jobs that ran
        self.resumed_s = 0.0  # the walls of resumed jobs: busy time, in no ratio
        self.bar = None
        if self.tty:
            from tqdm import tqdm

            self.bar = tqdm(total=len(self.est), file=self.stream, unit="job", dynamic_ncols=True,
                            bar_format="paper {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} jobs [{elapsed}{postfix}]")

    def add(self, name: str, estimate: float, kind: str | None = None) -> None:
        """A job written down late (``Later``) whose estimate was not in the plan's."""
        if kind is not None:
            self.kinds.setdefault(name, kind)
        if name not in self.est:
            self.est[name] = float(estimate)
            self.total += float(estimate)
            if self.bar is not None:
                self.bar.total = len(self.est)

    def _key(self, name: str) -> tuple[str, str | None]:
        return group_of(name), self.kinds.get(name)

    def _ratio(self) -> Callable[[str], float]:
        """A job's measured over estimated seconds: of the jobs of its group and kind that ran, else of
        its kind's, else of every job's."""
        by_kind: dict[str | None, list[float]] = {}
        for (_, kind), (m, e) in self.measured.items():
            got = by_kind.setdefault(kind, [0.0, 0.0])
            got[0], got[1] = got[0] + m, got[1] + e
        m, e = sum(v[0] for v in self.measured.values()), sum(v[1] for v in self.measured.values())
        overall = m / e if e > 0 else 1.0

        def ratio(name: str) -> float:
            key = self._key(name)
            for got in (self.measured.get(key), by_kind.get(key[1]) if key[1] is not None else None):
                if got is not None and got[1] > 0:
                    return got[0] / got[1]
            return overall

        return ratio

    def eta_s(self) -> float | None:
        """Seconds to the end (None before the first job that ran): the jobs not done at their group's
        measured ratio, less what the running ones have used, over the workers measured so far."""
        if self.first_run is None:
            return None
        now = self.clock()
        ratio = self._ratio()
        left = sum(e * ratio(n) for n, e in self.est.items() if n not in self.done and n not in self.running)
        left += sum(max(self.est.get(n, 0.0) * ratio(n) - (now - t), 0.0) for n, t in self.running.items())
        busy = sum(v[0] for v in self.measured.values()) + self.resumed_s + sum(now - t for t in self.running.values())
        since = self.first_start if self.first_start is not None else self.t0
        workers = max(min(busy / max(now - since, 1e-9), self.peak), 1.0)
        return left / workers

    def _status(self) -> str:
        eta = self.eta_s()
        share = 100 * self.done_est / self.total
        return f"{share:.0f}% of the estimate, ETA {'–' if eta is None else _minutes(eta)}"

    def _refresh(self) -> None:
        if self.bar is None:
            return
        names = sorted(self.running)
        run = f"; running {', '.join(names[:3])}{' ...' if len(names) > 3 else ''}" if names else ""
        eta = self.eta_s()
        self.bar.set_postfix_str(f"ETA {'–' if eta is None else _minutes(eta)}{run}", refresh=True)

    def start(self, name: str) -> None:
        self.running[name] = self.clock()
        self.first_start = self.running[name] if self.first_start is None else self.first_start
        self.peak = max(self.peak, len(self.running))
        self._refresh()

    def finish(self, name: str, how: str, reused: bool, wall_s: float | None = None, resumed: bool = False) -> None:
        """``wall_s``: the job's own wall time (its record's); else the time since its ``start``.
        ``resumed``: it ran on from a checkpoint, so its wall is part of its work."""
        started = self.running.pop(name, None)
        self.done[name] = reused
        est = self.est.get(name, 0.0)
        self.done_est += est
        if not reused:
            self.first_run = self.first_run if self.first_run is not None else self.clock()
            wall = wall_s if wall_s is not None and wall_s == wall_s else (
                self.clock() - started if started is not None else None)
            if wall is not None and resumed:
                self.resumed_s += float(wall)
            elif wall is not None and est > 0:
                got = self.measured.setdefault(self._key(name), [0.0, 0.0])
                got[0] += float(wall)
                got[1] += est
        if self.bar is not None:
            self.bar.update(1)
            self._refresh()
        else:
            self.say(f"paper: [{len(self.done)}/{len(self.est)}] {name}: {how}; {self._status()}")

    def tick(self) -> None:
        """A heartbeat line without a terminal, every ``heartbeat_s``; a redraw with one."""
        now = self.clock()
        if self.bar is not None:
            self._refresh()
        elif now - self.last_beat >= self.heartbeat_s:
            self.last_beat = now
            names = sorted(self.running)
            self.say(f"paper: {_minutes(now - self.t0)} elapsed, {len(self.done)}/{len(self.est)} jobs, "
                     f"{self._status()}; running: {', '.join(names) or 'none'}")

    def fail(self, name: str, log_path: str | None, tail: list[str]) -> None:
        lines = [f"paper: job {name} failed" + (f"; its log: {log_path}" if log_path else "")]
        lines += [f"  | {line}" for line in tail[-TAIL:]]
        for line in lines:
            self.write(line)

    def write(self, line: str) -> None:
        if self.bar is not None:
            self.bar.write(line, file=self.stream)
        else:
            self.say(line)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def summary(records, estimates: dict[str, float], wall_s: float, failed: int = 0) -> list[str]:
    """The closing lines: jobs run, reused and failed; per group the job-minutes that ran against
    their estimate; the wall time."""
    ran = [r for r in records if not r.reused]
    by: dict[str, list[float]] = {}
    for r in ran:
        got = by.setdefault(r.job.group, [0.0, 0.0])
        got[0] += r.wall_s / 60 if r.wall_s == r.wall_s else 0.0
        got[1] += estimates.get(r.job.name, 0.0) / 60
    measured, estimated = sum(v[0] for v in by.values()), sum(v[1] for v in by.values())
    out = [f"paper: {len(records)} jobs: {len(ran)} ran, {len(records) - len(ran)} reused, {failed} failed; "
           f"{_minutes(wall_s)} wall, {measured:.1f} job-minutes against {estimated:.1f} estimated"
           + (f" ({measured / estimated:.2f})" if estimated > 0 else "")]
    for g, (m, e) in sorted(by.items()):
        out.append(f"paper:   {g}: {m:.1f} job-min against {e:.1f} estimated" + (f" ({m / e:.2f})" if e > 0 else ""))
    return out
