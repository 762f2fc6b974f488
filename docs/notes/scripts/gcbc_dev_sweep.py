"""What the one-demo GCBC needs in the human world: a sweep on the development protocol.

Each cell is one setting on one task and one run. Run r fine-tunes GCBC alone
(``finetune.components=[gcbc]``, the other components keep what the store holds) on
development demo r // 2 with fine-tuning seed r, from pretraining ``--pretrainings[r % 2]``, and
plays the run's own 20 development episodes (``evaluate.seed=r``) with GCBC. A setting is a pair
of override lists: the fine-tuning's and the evaluation's. Settings with the same fine-tuning
overrides follow one another in a run, so the fine-tuning is reused (its key is unchanged).

    # one process per pretraining, one core each, then the table
    .venv/bin/python docs/notes/scripts/gcbc_dev_sweep.py run --worker 0 --out sweep.jsonl \
        --tasks task1,task2 --settings default,noise02 &
    .venv/bin/python docs/notes/scripts/gcbc_dev_sweep.py run --worker 1 --out sweep.jsonl ... &
    .venv/bin/python docs/notes/scripts/gcbc_dev_sweep.py table sweep.jsonl

``table`` prints, per setting and task, the mean success over the runs with its two-level 95%
interval (pretrainings, then runs within them: ``paper.aggregate.cell_levels``), the mean subtasks
done, the runs, and in how many of them it scored above and below ``default`` on the same run
(``+a-b``); its JSON adds where the failed episodes broke (the chain report) and the mean policy
changes per episode. As its last line, one JSON object.
The store must hold the pretrainings named (``make paper PRESET=human paper.seed=1`` registers
``@pretrained-p1000-human`` and ``-p1001-``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")
BIN = Path(sys.executable).parent / "lit-switch"

SETTINGS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {  # name: (fine-tuning, evaluation overrides)
    "pretrained": (("demos=0",), ()),  # the pretrained GCBC, no fine-tuning
    "default": ((), ()),  # 5k steps, 2% demo, EMA 0.999, Euclidean look-up over the whole demo
    "window20": ((), ("retrieval.window=20",)),
    "window40": ((), ("retrieval.window=40",)),
    "goal_h9": ((), ("retrieval.horizon=9",)),
    "goal_h5": ((), ("retrieval.horizon=5",)),
    "goal_h20": ((), ("retrieval.horizon=20",)),
    "steps2500": (("finetune.gcbc.max_steps=2500",), ()),
    "steps10k": (("finetune.gcbc.max_steps=10000",), ()),
    "steps20k": (("finetune.gcbc.max_steps=20000",), ()),
    "steps100k": (("finetune.gcbc.max_steps=100000",), ()),
    "share10": (("finetune.gcbc.demo_share=0.1",), ()),
    "share25": (("finetune.gcbc.demo_share=0.25",), ()),
    "no_ema": (("finetune.gcbc.ema=null",), ()),
    "lr1e-4": (("finetune.gcbc.lr=1e-4",), ()),
    "lr2e-3": (("finetune.gcbc.lr=2e-3",), ()),
    "noise01": (("finetune.gcbc.demo_noise=0.01",), ()),
    "noise03": (("finetune.gcbc.demo_noise=0.03",), ()),
    "noise10": (("finetune.gcbc.demo_noise=0.1",), ()),
    "noise03_share10": (("finetune.gcbc.demo_noise=0.03", "finetune.gcbc.demo_share=0.1"), ()),
    "l2sp0.01": (("finetune.gcbc.l2sp=0.01",), ()),
    "l2sp0.1": (("finetune.gcbc.l2sp=0.1",), ()),
    "l2sp0.1_steps20k": (("finetune.gcbc.l2sp=0.1", "finetune.gcbc.max_steps=20000"), ()),
    "learned": (("finetune.components=[gcbc,distance]",), ("retrieval.metric=learned",)),
    "l2sp0.001": (("finetune.gcbc.l2sp=0.001",), ()),
    # the neighbours of a 10% demo share: the share halved and doubled, the steps halved and doubled
    "share05": (("finetune.gcbc.demo_share=0.05",), ()),
    "share20": (("finetune.gcbc.demo_share=0.2",), ()),
    "share10_steps2500": (("finetune.gcbc.demo_share=0.1", "finetune.gcbc.max_steps=2500"), ()),
    "share10_steps10k": (("finetune.gcbc.demo_share=0.1", "finetune.gcbc.max_steps=10000"), ()),
    "share10_window20": (("finetune.gcbc.demo_share=0.1",), ("retrieval.window=20",)),
    "share10_h20": (("finetune.gcbc.demo_share=0.1",), ("retrieval.horizon=20",)),
    "share10_l2sp0.001": (("finetune.gcbc.demo_share=0.1", "finetune.gcbc.l2sp=0.001"), ()),
    # the switches on a 10% demo share (run with --agents and every component): the stall hand-over
    "share10_stall20": (("finetune.gcbc.demo_share=0.1",), ("switch.stall=20",)),
    "share10_stall40": (("finetune.gcbc.demo_share=0.1",), ("switch.stall=40",)),
    "default_stall20": ((), ("switch.stall=20",)),
}


def run_overrides(run: int, pretrainings: list[int], episodes: int) -> list[str]:
    """Run r: development demo r // 2, fine-tuning seed r, pretraining r mod P, episode group r."""
    p = pretrainings[run % len(pretrainings)]
    return ["protocol=development", f"demo_index={run // 2}", f"seed={run}", f"pretrain_seed={p}",
            "evaluate.stream=development", f"evaluate.seed={run}", f"seeds={episodes}"]


def cell(task: str, setting: str, run: int, args) -> list[dict]:
    """Fine-tune (unless the setting has no demo) and evaluate ``--agents``; one row per agent."""
    ft, ev = SETTINGS[setting]
    common = ["preset=human", f"task={task}", *run_overrides(run, args.pretrainings, args.episodes),
              f"agents=[{','.join(args.agents)}]", "evaluate.workers=1", "trainer.progress_bar=false"]
    t0 = time.perf_counter()
    if "demos=0" not in ft:
        comps = [o for o in ft if o.startswith("finetune.components=")] or [f"finetune.components=[{args.components}]"]
        rest = [o for o in ft if not o.startswith("finetune.components=")]
        subprocess.run([str(BIN), "finetune", *common, "demos=1", *comps, *rest, "finetune.evaluate=false"],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    out = subprocess.run([str(BIN), "evaluate", *common, *(ft if "demos=0" in ft else ["demos=1"]), *ev, "--json"],
                         check=True, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True).stdout
    res = json.loads(out.strip().splitlines()[-1])
    secs = round(time.perf_counter() - t0, 1)
    return [{"setting": setting, "task": task, "run": run, "agent": a,
             "pretrain_seed": args.pretrainings[run % len(args.pretrainings)], "success": g["success_rate"],
             "episodes": int(res["seeds"]), "subtasks": g["mean_reward"], "switches": g.get("switches"),
             "chain": g.get("chain"), "run_id": res.get("run_id"), "seconds": secs, "finetune": list(ft),
             "evaluate": list(ev)} for a, g in res["agents"].items()]


def do_run(args) -> int:
    done = set()
    if Path(args.out).exists():
        for line in Path(args.out).read_text().splitlines():
            r = json.loads(line)
            done.add((r["setting"], r["task"], r["run"]))
    runs = [r for r in range(args.runs) if r % args.workers == args.worker and (not args.only_runs or r in args.only_runs)]
    for run in runs:
        for task in args.tasks:
            for setting in args.settings:
                if (setting, task, run) in done:
                    continue
                rows = cell(task, setting, run, args)
                with open(args.out, "a") as f:
                    f.write("".join(json.dumps(row) + "\n" for row in rows))
                for row in rows:
                    print(f"{setting:18s} {task} run {run} {row['agent']}: {row['success']:.2f} ({row['subtasks']:.2f} "
                          f"subtasks, {row['switches'] or 0:.1f} switches) in {row['seconds']:.0f} s", flush=True)
    return 0


def do_table(args) -> int:
    sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "src"))
    from lit_switch.paper.aggregate import cell_levels

    rows = [json.loads(x) for f in args.files for x in Path(f).read_text().splitlines() if x.strip()]
    for r in rows:  # rows of the GCBC-only sweep carry no agent: GCBC's
        r.setdefault("agent", "gcbc")
        r["setting"] = r["setting"] if r["agent"] == "gcbc" else f"{r['setting']}:{r['agent']}"
    out = []
    base = {(r["task"], r["run"]): r["success"] for r in rows if r["setting"] == "default"}
    settings = list(dict.fromkeys(r["setting"] for r in rows))
    tasks = sorted({r["task"] for r in rows})
    print(f"{'setting':30s} " + " ".join(f"{t:>26s}" for t in tasks))
    for s in settings:
        line = f"{s:30s} "
        for t in tasks:
            rs = sorted((r for r in rows if r["setting"] == s and r["task"] == t), key=lambda r: r["run"])
            if not rs:
                line += f"{'':>26s} "
                continue
            lv = cell_levels([r["success"] for r in rs], [r["episodes"] for r in rs],
                             [r["pretrain_seed"] for r in rs], 2000, 0)
            sub = sum(r["subtasks"] for r in rs) / len(rs)
            switches = sum(r.get("switches") or 0.0 for r in rs) / len(rs)
            where = Counter()
            for r in rs:
                for k, v in ((r.get("chain") or {}).get("subtasks") or {}).items():
                    where[k] += v
            pairs = [(r["success"], base[(t, r["run"])]) for r in rs if (t, r["run"]) in base and s != "default"]
            out.append({"setting": s, "task": t, "runs": len(rs), "mean": lv["mean"], "ci95": lv["ci95"],
                        "above_default": sum(a > b for a, b in pairs), "below_default": sum(a < b for a, b in pairs),
                        "subtasks": sub, "switches": switches, "per_run": [r["success"] for r in rs], "broke_at": dict(where),
                        "modes": dict(sum((Counter((r.get("chain") or {}).get("modes") or {}) for r in rs), Counter()))})
            vs = f"+{out[-1]['above_default']}-{out[-1]['below_default']}" if pairs else "    "
            line += f"{100 * lv['mean']:4.0f}% [{100 * lv['ci95'][0]:3.0f},{100 * lv['ci95'][1]:4.0f}] {sub:4.2f} n{len(rs)} {vs:5s}"
        print(line)
    print(json.dumps({"name": "gcbc_dev_sweep", "cells": out}))
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--out", required=True, help="JSON lines, appended; cells already there are skipped")
    r.add_argument("--tasks", type=lambda s: s.split(","), default=["task1", "task2"])
    r.add_argument("--settings", type=lambda s: s.split(","), default=["default"])
    r.add_argument("--runs", type=int, default=6)
    r.add_argument("--worker", type=int, default=0, help="this process takes the runs r with r mod --workers = this")
    r.add_argument("--workers", type=int, default=2)
    r.add_argument("--only-runs", type=lambda s: [int(x) for x in s.split(",")], default=None,
                   help="of this worker's runs, only these (a setting pruned after its first runs)")
    r.add_argument("--pretrainings", type=lambda s: [int(x) for x in s.split(",")], default=[1000, 1001])
    r.add_argument("--episodes", type=int, default=20)
    r.add_argument("--agents", type=lambda s: s.split(","), default=["gcbc"])
    r.add_argument("--components", default="gcbc", help="finetune.components of the settings that do not name theirs")
    t = sub.add_parser("table")
    t.add_argument("files", nargs="+")
    args = ap.parse_args()
    bad = [s for s in getattr(args, "settings", []) if s not in SETTINGS]
    if bad:
        ap.error(f"unknown setting(s) {bad}: use {', '.join(SETTINGS)}")
    return do_run(args) if args.cmd == "run" else do_table(args)


if __name__ == "__main__":
    sys.exit(main())
