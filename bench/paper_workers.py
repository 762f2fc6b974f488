"""Benchmark: `lit-switch paper` with workers=N against workers=1 on the same plan.

Why: `make paper` runs its jobs side by side (`workers`, pipelines/paper.py and paper/schedule.py);
on 2 cores the target is >= 1.6x the one-process wall time. Twice the whole default plan (hours)
does not fit a benchmark run, so by default this times a whole plan at the smoke preset's
budgets: every job family of `make paper` (Tables 1-5, unseen orders, sensitivity, look-up, the
probe, the start-distance sweep and the demo-centred tables, with their dependencies), each job
tiny. It overstates what the default plan gains where its jobs are short and fixed costs (process
start, loading the data, MLflow) dominate, and understates nothing the scheduler does.

Each arm gets its own store in a temporary folder: the same data, the same pretraining (not
timed; identical by the seed), then `lit-switch paper` timed with workers=1 and workers=N. Both
write results.md; the benchmark also says whether the two are the same apart from the
wall-time column (tests/test_paper.py checks that on fake data).

Prints, as its LAST line, one JSON object: name, value (speed-up t1 / tN), baseline (1.0: the
one-process plan), ratio (value / baseline), target (1.6), t1_s, tN_s, jobs, same_results.

    .venv/bin/python bench/paper_workers.py [--workers 2] [--data DIR] [--keep DIR] [key=value ...]

Extra key=value arguments go to every command (e.g. a smaller plan: paper.tasks=[task3,task4]).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET = 1.6
ROOT = Path(__file__).resolve().parent.parent
CLI = [sys.executable, "-m", "lit_switch.cli"]


def _run(args: list[str], env: dict[str, str], log: Path) -> float:
    """One CLI call, its output to ``log``; the wall seconds. A failure stops the benchmark."""
    t = time.perf_counter()
    with open(log, "w") as fh:
        rc = subprocess.call([*CLI, *args], env=env, stdout=fh, stderr=subprocess.STDOUT, cwd=ROOT)
    if rc != 0:
        sys.exit(f"paper_workers: {' '.join(args[:2])} failed (rc {rc}); see {log}")
    return time.perf_counter() - t


def _results(path: Path) -> str:
    """results.md without what differs between runs by design (``paper.document.measured_part``:
    the command, wall times, run ids); the same test as tests/test_paper.py's."""
    from lit_switch.paper.document import measured_part

    return measured_part(path.read_text())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--preset", default="smoke")
    ap.add_argument("--data", default=None, help="a generated dataset of the preset (default: generated here)")
    ap.add_argument("--keep", default=None, help="keep the stores and logs in this folder")
    a, extra = ap.parse_known_args()
    base = Path(a.keep) if a.keep else Path(tempfile.mkdtemp(prefix="paper-workers-"))
    base.mkdir(parents=True, exist_ok=True)
    env = {k: v for k, v in os.environ.items() if not k.startswith("MLFLOW_")}
    env.update(MLFLOW_DISABLE_TELEMETRY="true", PYTHONWARNINGS="ignore")
    common = [f"preset={a.preset}", "trainer.progress_bar=false", *extra]
    data = Path(a.data) if a.data else base / "data"
    if not a.data:
        _run(["data", "generate", *common, f"out={data}"], env, base / "generate.log")
    walls, jobs = {}, 0
    for n in (1, a.workers):
        arm = base / f"workers{n}"
        shutil.rmtree(arm, ignore_errors=True)
        arm.mkdir()
        args = [*common, f"out={data}", f"paths.mlruns={arm / 'mlruns'}", f"paper.out={arm / 'out'}"]
        _run(["pretrain", *args, "workers=1"], env, arm / "pretrain.log")
        walls[n] = _run(["paper", *args, f"workers={n}"], env, arm / "paper.log")
        m = re.search(r"paper: (\d+) jobs \(\+ (\d+)", (arm / "paper.log").read_text())
        jobs = int(m.group(1)) + int(m.group(2)) if m else jobs
        print(f"workers={n}: {walls[n]:.1f} s", file=sys.stderr)
    same = _results(base / "workers1" / "out" / "results.md") == _results(
        base / f"workers{a.workers}" / "out" / "results.md")
    speed = walls[1] / walls[a.workers]
    print(f"| workers | wall (s) |\n|---|---|\n| 1 | {walls[1]:.1f} |\n| {a.workers} | {walls[a.workers]:.1f} |")
    print(f"speed-up {speed:.2f}x (target {TARGET}x), {jobs} jobs, results.md the same: {same}")
    if not a.keep:
        shutil.rmtree(base, ignore_errors=True)
    print(json.dumps({"name": "paper_workers", "value": round(speed, 3), "baseline": 1.0, "ratio": round(speed, 3),
                      "target": TARGET, "t1_s": round(walls[1], 1), f"t{a.workers}_s": round(walls[a.workers], 1),
                      "workers": a.workers, "preset": a.preset, "jobs": jobs, "same_results": same}))


if __name__ == "__main__":
    main()
