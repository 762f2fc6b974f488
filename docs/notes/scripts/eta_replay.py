"""The ETA of ``make paper``'s display, replayed on a finished run: what it would have said, and when.

Reads a driver log of ``lit-switch paper`` (its ``paper: [k/N] NAME: ran in X s ... (run ID)``
lines, each stamped with its epoch and a tab where the log was written so), takes each job's end from
its stamp, or else its start from its MLflow run (the store of the overrides given) and its end
as that start plus the job's wall time, and feeds the starts and ends in time order to
``paper.progress.Progress`` on a clock of its own, with the plan's estimates (``paper.cost``,
the same overrides as the run). At each share of the estimate asked for, it prints the ETA shown
against the time the run actually took from there. Last line: one JSON object.

    PYTHONPATH=src .venv/bin/python docs/notes/scripts/eta_replay.py driver.log \
        preset=human paper.seed=1 paper.heldout.count=0 ... --at 0.25,0.5,0.75 --save docs/notes/logs/x.tsv
    PYTHONPATH=src .venv/bin/python docs/notes/scripts/eta_replay.py docs/notes/logs/x.tsv --rule last-third

``--save`` writes the replay's jobs (name, start, end, estimate, kind) as a TSV, which the script
then reads in place of a log and a store (a TSV saved without the kind column gets each job's kind
from its name, ``kind_of``). A sixth column, ``resumed`` (1 or 0), marks a job that ran on from a
checkpoint, as the display is told; a driver log cannot say it, and such a job's MLflow run starts
where its first, interrupted attempt did, so its row is written by hand (start: its submission). (``docs/notes/logs/`` holds those of the runs benchmarks.md
reports). ``--rule last-third`` replays the rule the display had before: the estimate left at the
rate of the estimate worked off over the last third of the elapsed time (at least 60 s).
"""

from __future__ import annotations

import argparse
import io
import json
import re
import sys
from pathlib import Path

LINE = re.compile(r"^(?:(\d+)\t)?paper: \[\d+/\d+\] (\S+): ran in ([\d.]+) s .*\(run ([0-9a-f]{32})\)")


def last_third(base):
    """``Progress`` with the rule before the per-group one (its ``eta_s`` as it was)."""

    class LastThird(base):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.hist = [(self.t0, 0.0)]  # (time, estimate of the jobs that ran) at each such job's end

        def finish(self, name, how, reused, wall_s=None, resumed=False):
            super().finish(name, how, reused, wall_s, resumed)
            if not reused:
                self.hist.append((self.clock(), self.hist[-1][1] + self.est.get(name, 0.0)))

        def eta_s(self):
            ran = self.hist[-1][1]
            if self.first_run is None or ran <= 0:
                return None
            now = self.clock()
            since = now - max((now - self.t0) / 3.0, 60.0)
            t, e = next(((t, e) for t, e in reversed(self.hist) if t <= since), self.hist[0])
            rate = (ran - e) / max(now - t, 1e-9)
            if rate <= 0:
                rate = ran / max(now - self.t0, 1e-9)
            return max(self.total - self.done_est, 0.0) / rate

    return LastThird


def kind_of(name: str) -> str:
    """A job's kind from its name, as the plans make them (checked against every preset's plan)."""
    group = name.partition("/")[0]
    if group == "pretrain":
        return "pretrain"
    if group == "table1":  # the ideal dataset's pretraining, its 0-demo evaluations, the fine-tunings
        return "pretrain" if "/demos=" not in name else "evaluate" if "/demos=0/" in name else "finetune"
    if group == "sensitivity":
        return "finetune" if "/param=default/" in name else "evaluate"
    if group in ("main", "heldout", "heldout_dev", "unseen"):
        return "finetune"
    return "probe" if group.startswith("probe") else "evaluate"


def read_events(args, overrides) -> tuple[list, dict, dict, set]:
    """(events, estimates, kinds, the resumed jobs) from a saved TSV, or from a driver log and the
    store of ``overrides`` (no job resumed)."""
    if args.log.endswith(".tsv"):
        events, est, kinds, resumed = [], {}, {}, set()
        for line in open(args.log, encoding="utf-8").read().splitlines()[1:]:
            name, start, end, e, *more = line.split("\t")
            events += [(float(start), 0, name), (float(end), 1, name, float(end) - float(start))]
            est[name], kinds[name] = float(e), more[0] if more else kind_of(name)
            if more[1:] == ["1"]:
                resumed.add(name)
        return events, est, kinds, resumed
    from lit_switch.config import load_config
    from lit_switch.pipelines.paper import estimates, heldout_draws, plan
    from lit_switch.registry.store import client

    cfg = load_config(overrides)
    jobs = plan(cfg, heldout_draws(cfg))  # the draws: cached where the run made them
    est = estimates(cfg, jobs)
    kinds = {n: kind_of(n) for n in est} | {j.name: j.kind for j in jobs}
    c = client(cfg)
    events = []
    for line in open(args.log, encoding="utf-8", errors="replace"):
        m = LINE.match(line.strip())
        if not m:
            continue
        stamp, name, wall, run_id = m.group(1), m.group(2), float(m.group(3)), m.group(4)
        if name not in est:
            raise SystemExit(f"eta_replay: job {name} of the log is not in the plan of these overrides: give the run's own")
        if stamp:  # a log stamped line by line (the epoch, a tab): the line is the job's end
            events += [(float(stamp) - wall, 0, name), (float(stamp), 1, name, wall)]
        else:  # a pretraining's run ends before its last fit does: its start, and the job's wall
            start = c.get_run(run_id).info.start_time / 1000.0
            events += [(start, 0, name), (start + wall, 1, name, wall)]
    return events, est, kinds, set()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log", help="a driver log (with the overrides of its run), or a TSV that --save wrote")
    ap.add_argument("--at", default="0.25,0.5,0.75", help="shares of the plan's estimate done")
    ap.add_argument("--rule", default="groups", choices=["groups", "last-third"])
    ap.add_argument("--save", default=None, help="write the replay's jobs as a TSV")
    ap.add_argument("--minutes", default=None, help="minutes after the first start at which to read the ETA as well "
                    "(what a heartbeat line would show), e.g. 5,10,15")
    args, overrides = ap.parse_known_args()

    from lit_switch.paper.progress import Progress

    events, est, kinds, resumed = read_events(args, overrides)
    ran = sum(1 for ev in events if ev[1] == 1)
    names = {ev[2] for ev in events}
    left_out = sorted(n for n in est if n not in names)  # jobs the plan has now and the run did not (a newer plan)
    est = {n: e for n, e in est.items() if n in names}
    events.sort()
    if args.save:
        start = {ev[2]: ev[0] for ev in events if ev[1] == 0}
        rows = [f"{ev[2]}\t{start[ev[2]]:.3f}\t{ev[0]:.3f}\t{est[ev[2]]:.3f}\t{kinds[ev[2]]}\t{int(ev[2] in resumed)}"
                for ev in events if ev[1] == 1]
        Path(args.save).write_text("name\tstart\tend\testimate\tkind\tresumed\n" + "\n".join(rows) + "\n", encoding="utf-8")
    t0, t_end = events[0][0], max(ev[0] for ev in events if ev[1] == 1)
    now = [t0]
    cls = last_third(Progress) if args.rule == "last-third" else Progress
    prog = cls(est, kinds=kinds, tty=False, say=lambda _: None, clock=lambda: now[0], stream=io.StringIO())
    marks = [float(x) for x in args.at.split(",")]
    got, first = [], None
    beats = [t0 + 60 * float(x) for x in args.minutes.split(",")] if args.minutes else []

    def heartbeat(upto: float) -> None:
        while beats and beats[0] <= upto:
            now[0] = beats.pop(0)
            eta, left = prog.eta_s(), t_end - now[0]
            got.append({"minute": round((now[0] - t0) / 60, 1), "eta_min": None if eta is None else round(eta / 60, 1),
                        "left_min": round(left / 60, 1)})
            print(f"at minute {got[-1]['minute']}: ETA {got[-1]['eta_min']} min, took {got[-1]['left_min']} min")

    for t, kind, name, *wall in events:
        heartbeat(t)
        now[0] = t
        if kind == 0:
            prog.start(name)
            continue
        prog.finish(name, "ran", reused=False, wall_s=wall[0], resumed=name in resumed)
        eta = prog.eta_s()
        if first is None and eta is not None:
            first = {"after_s": t - t0, "eta_min": eta / 60, "left_min": (t_end - t) / 60}
        share = prog.done_est / prog.total
        while marks and share >= marks[0]:
            left = t_end - t
            got.append({"share": marks.pop(0), "at_share": round(share, 3), "elapsed_min": round((t - t0) / 60, 1),
                        "eta_min": round(eta / 60, 1), "left_min": round(left / 60, 1),
                        "error": round((eta - left) / left, 3) if left > 0 else None})
            print(f"at {100 * share:.0f}% of the estimate ({got[-1]['elapsed_min']} min in): ETA {got[-1]['eta_min']} min, "
                  f"took {got[-1]['left_min']} min, {100 * got[-1]['error']:+.0f}%")
    print(json.dumps({"name": "eta_replay", "rule": args.rule, "jobs": ran, "plan_jobs_not_in_log": len(left_out), "wall_min": round((t_end - t0) / 60, 1),
                      "first": first, "marks": got}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
