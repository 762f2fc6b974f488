"""The driver's view of a plan: one progress display, weighted by each job's estimated cost, with an ETA.

Each job weighs its estimate (``paper.cost``: core-seconds). The ETA is the estimate still to do
divided by the rate at which the jobs that ran (not the reused ones) have worked off their
estimates per wall-clock second over the last third of the elapsed time, so it carries the host's
speed, its load and the number of workers, whatever the estimate's own scale, and follows a plan
whose early jobs weigh more than their estimates (the smoke plan's fine-tunings: 4.4x; its other
groups 2.5-3x). It is shown from the first job that ran.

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

MIN_WINDOW_S = 60.0  # the ETA's rate window: the last third of the elapsed time, at least this


def _minutes(s: float) -> str:
    return f"{s / 60:.1f} min"


class Progress:
    """``estimates``: job name -> estimated core-seconds (every job of the plan, the later ones included)."""

    def __init__(self, estimates: dict[str, float], *, tty: bool | None = None, say: Callable[[str], None] | None = None,
                 heartbeat_s: float = 300.0, clock: Callable[[], float] = time.monotonic, stream=None):
        self.stream = stream or sys.stderr
        self.tty = bool(self.stream.isatty()) if tty is None else tty
        self.say = say or (lambda line: print(line, file=self.stream, flush=True))
        self.est, self.clock, self.heartbeat_s = dict(estimates), clock, float(heartbeat_s)
        self.total = max(sum(self.est.values()), 1e-9)
        self.t0 = self.last_beat = clock()
        self.done: dict[str, bool] = {}  # name -> reused
        self.running: dict[str, float] = {}
        self.ran_est = self.done_est = 0.0
        self.first_run: float | None = None
        self.history: list[tuple[float, float]] = [(self.t0, 0.0)]  # (time, ran_est) at each ran job's end
        self.bar = None
        if self.tty:
            from tqdm import tqdm

            self.bar = tqdm(total=len(self.est), file=self.stream, unit="job", dynamic_ncols=True,
                            bar_format="paper {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} jobs [{elapsed}{postfix}]")

    def add(self, name: str, estimate: float) -> None:
        """A job written down late (``Later``) whose estimate was not in the plan's."""
        if name not in self.est:
            self.est[name] = float(estimate)
            self.total += float(estimate)
            if self.bar is not None:
                self.bar.total = len(self.est)

    def eta_s(self) -> float | None:
        """Seconds to the end at the recent rate of the jobs that ran (None before the first): the
        estimate they worked off over the last third of the elapsed time (at least ``MIN_WINDOW_S``),
        or since the start where that window saw none finish."""
        if self.first_run is None or self.ran_est <= 0:
            return None
        now = self.clock()
        since = now - max((now - self.t0) / 3.0, MIN_WINDOW_S)
        t, est = next(((t, e) for t, e in reversed(self.history) if t <= since), self.history[0])
        rate = (self.ran_est - est) / max(now - t, 1e-9)
        if rate <= 0:
            rate = self.ran_est / max(now - self.t0, 1e-9)
        return max(self.total - self.done_est, 0.0) / rate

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
        self._refresh()

    def finish(self, name: str, how: str, reused: bool) -> None:
        self.running.pop(name, None)
        self.done[name] = reused
        est = self.est.get(name, 0.0)
        self.done_est += est
        if not reused:
            self.ran_est += est
            self.first_run = self.first_run if self.first_run is not None else self.clock()
            self.history.append((self.clock(), self.ran_est))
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
