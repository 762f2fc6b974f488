"""Benchmark: `lit-switch paper` on a Ray cluster of 2 nodes x 1 CPU against 1 node x 1 CPU.

Why: `make paper` runs its jobs as Ray tasks (paper/cluster.py), on one machine or many; the
target is >= 1.6x the one-node wall time with the same measured part of results.md
(`paper.document.measured_part`: no run ids, commits or wall times). Both clusters are
`ray.cluster_utils.Cluster`s on this machine (dashboard off), joined by `lit-switch paper`
through RAY_ADDRESS as a cluster on other machines would be. The whole default plan twice
(hours) does not fit a benchmark run, so by default this times a subset of the plan at the smoke
preset's budgets (`SUBSET`, 40 jobs at the smoke grid of 2 runs per cell): Tables 2-5 for task3 and task4, Table 1's subtask-local
columns for task3, the task4 sensitivity sweep, the probe, the start-distance jobs, the look-up
and demo-centred tables, with their dependencies, on real kitchen data (`data generate
preset=smoke`). Extra key=value arguments go to every command, after `SUBSET`.

Each arm gets its own copy of one pretrained store (pretrained once, not timed: the same world,
so both arms run the same jobs). Ray binds the machine's network address, so this runs only in
a network namespace with only loopback up:

    unshare -n sh -c 'ip link set lo up && exec .venv/bin/python bench/ray_nodes.py [--data DIR] [--keep DIR]'

Prints, as its LAST line, one JSON object: name, value (speed-up t1 / t2), baseline (1.0: one
node), ratio (value / baseline), target (1.6), t1_s, t2_s, jobs, same_results, nodes_used (the
nodes the 2-node arm's jobs ran on, from their `ray.node_id` tags), load5_1 / load5_2 (the
machine's 5-minute load average at the end of each arm: what else shared its cores), cores.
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
SUBSET = ("seeds=2", "paper.tasks=[task3,task4]", "paper.table1.tasks=[task3]", "paper.table1.ideal=false",
          "paper.unseen=[]", "paper.sensitivity.tasks=[task4]")


def _run(args: list[str], env: dict[str, str], log: Path) -> float:
    """One CLI call, its output to ``log``; the wall seconds. A failure stops the benchmark."""
    t = time.perf_counter()
    with open(log, "w") as fh:
        rc = subprocess.call([*CLI, *args], env=env, stdout=fh, stderr=subprocess.STDOUT, cwd=ROOT)
    if rc != 0:
        sys.exit(f"ray_nodes: {' '.join(args[:2])} failed (rc {rc}); see {log}")
    return time.perf_counter() - t


def _arm(nodes: int, args: list[str], env: dict[str, str], log: Path) -> float:
    """``lit-switch paper`` on a fresh local cluster of ``nodes`` x 1 CPU; the wall seconds of the command."""
    from ray.cluster_utils import Cluster

    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
    for _ in range(nodes - 1):
        cluster.add_node(num_cpus=1)
    try:
        cluster.wait_for_nodes()
        return _run(["paper", *args], {**env, "RAY_ADDRESS": cluster.address}, log)
    finally:
        cluster.shutdown()


def _nodes_used(store: Path) -> int:
    from mlflow.tracking import MlflowClient

    c = MlflowClient(f"sqlite:///{store / 'mlflow.db'}")
    exps = [e.experiment_id for e in c.search_experiments() if e.name != "Default"]
    return len({r.data.tags["ray.node_id"] for r in c.search_runs(exps, "", max_results=5000)
                if "ray.node_id" in r.data.tags and "paper.key" in r.data.tags})


def main() -> None:
    from lit_switch.paper.cluster import NETNS, loopback_only
    from lit_switch.paper.document import measured_part

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="smoke")
    ap.add_argument("--data", default=None, help="a generated dataset of the preset (default: generated here)")
    ap.add_argument("--keep", default=None, help="keep the stores and logs in this folder")
    a, extra = ap.parse_known_args()
    if not loopback_only():
        sys.exit("ray_nodes: Ray binds the machine's network address: run it in a namespace with only loopback up, "
                 + NETNS.replace("CMD", ".venv/bin/python bench/ray_nodes.py"))
    base = Path(a.keep) if a.keep else Path(tempfile.mkdtemp(prefix="ray-nodes-"))
    base.mkdir(parents=True, exist_ok=True)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("MLFLOW_", "RAY_ADDRESS"))}
    env.update(MLFLOW_DISABLE_TELEMETRY="true", PYTHONWARNINGS="ignore")
    common = [f"preset={a.preset}", "trainer.progress_bar=false", *SUBSET, *extra]
    data = Path(a.data) if a.data else base / "data"
    if not a.data:
        _run(["data", "generate", *common, f"out={data}"], env, base / "generate.log")
    pretrained = base / "pretrained"
    shutil.rmtree(pretrained, ignore_errors=True)
    _run(["pretrain", *common, f"out={data}", f"paths.mlruns={pretrained}", "workers=1"], env,
         base / "pretrain.log")
    walls, jobs, parts, loads = {}, 0, {}, {}
    for n in (1, 2):
        arm = base / f"nodes{n}"
        shutil.rmtree(arm, ignore_errors=True)
        arm.mkdir()
        shutil.copytree(pretrained, arm / "mlruns")
        args = [*common, f"out={data}", f"paths.mlruns={arm / 'mlruns'}", f"paper.out={arm / 'out'}"]
        walls[n] = _arm(n, args, env, arm / "paper.log")
        loads[n] = round(os.getloadavg()[1], 2)  # 5-min load average at the end: other work shares the cores
        m = re.search(r"paper: (\d+) jobs \(\+ (\d+)", (arm / "paper.log").read_text())
        jobs = int(m.group(1)) + int(m.group(2)) if m else jobs
        parts[n] = measured_part((arm / "out" / "results.md").read_text())
        print(f"{n} node(s) x 1 CPU: {walls[n]:.1f} s", file=sys.stderr)
    same = parts[1] == parts[2]
    used = _nodes_used(base / "nodes2" / "mlruns")
    speed = walls[1] / walls[2]
    print(f"| cluster | wall (s) |\n|---|---|\n| 1 node x 1 CPU | {walls[1]:.1f} |\n| 2 nodes x 1 CPU | {walls[2]:.1f} |")
    print(f"speed-up {speed:.2f}x (target {TARGET}x), {jobs} jobs, measured part the same: {same}, "
          f"2-node arm's jobs ran on {used} node(s)")
    if not a.keep:
        shutil.rmtree(base, ignore_errors=True)
    print(json.dumps({"name": "ray_nodes", "value": round(speed, 3), "baseline": 1.0, "ratio": round(speed, 3),
                      "target": TARGET, "t1_s": round(walls[1], 1), "t2_s": round(walls[2], 1), "preset": a.preset,
                      "jobs": jobs, "same_results": same, "nodes_used": used, "load5_1": loads[1],
                      "load5_2": loads[2], "cores": os.cpu_count()}))


if __name__ == "__main__":
    main()
