"""The dry run's estimate against the wall times a finished ``make paper`` recorded, per job group.

    .venv/bin/lit-switch paper preset=default dry_run=true > /tmp/plan.txt
    .venv/bin/python docs/notes/scripts/cost_against_jobs.py /tmp/plan.txt docs/results.md

Reads the dry run's job list (kind, estimated minutes, name) and the "Jobs" table of results.md
(job, run, wall seconds, reused), and prints per group: jobs, estimated and measured job-minutes,
and their ratio. A job reused from an earlier invocation keeps the wall time it was run in; one the
dry run names otherwise counts at its group's mean estimate.
"""

from __future__ import annotations

import re
import sys
from collections import defaultdict


def plan(path: str) -> dict[str, float]:
    out = {}
    for line in open(path):
        m = re.match(r"^(evaluate|finetune|pretrain|probe)\s+([0-9.]+)\s+(?:stored\s+|to-run\s+)?(\S+)$", line.strip())
        if m:
            out[m.group(3)] = float(m.group(2))
    return out


def measured(path: str) -> dict[str, float]:
    out, inside = {}, False
    for line in open(path):
        if line.startswith("## Jobs"):
            inside = True
        elif inside and line.startswith("## "):
            break
        elif inside and line.startswith("| ") and not line.startswith("| job"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            try:
                out[cells[0]] = float(cells[2]) / 60
            except (ValueError, IndexError):
                continue
    return out


def main(plan_path: str, results_path: str) -> None:
    est, got = plan(plan_path), measured(results_path)
    # a job the dry run names otherwise (a held-out sequence its draw, which assumes the expert
    # performs every candidate, did not pick) is estimated as its group's mean job
    by_group = defaultdict(list)
    for name, minutes in est.items():
        by_group[name.split("/")[0]].append(minutes)
    groups = defaultdict(lambda: [0, 0.0, 0.0])
    for name, minutes in got.items():
        group = name.split("/")[0]
        if name not in est and group not in by_group:
            continue
        g = groups[group]
        g[0] += 1
        g[1] += est[name] if name in est else sum(by_group[group]) / len(by_group[group])
        g[2] += minutes
    print(f"{'group':<22} {'jobs':>4} {'est. min':>9} {'measured':>9} {'ratio':>6}")
    tot = [0, 0.0, 0.0]
    for k in sorted(groups):
        n, e, m = groups[k]
        tot = [tot[0] + n, tot[1] + e, tot[2] + m]
        print(f"{k:<22} {n:>4} {e:>9.1f} {m:>9.1f} {m / e if e else float('nan'):>6.2f}")
    print(f"{'all':<22} {tot[0]:>4} {tot[1]:>9.1f} {tot[2]:>9.1f} {tot[2] / tot[1]:>6.2f}")


if __name__ == "__main__":
    main(*sys.argv[1:3])
