"""Learning curves in closed loop: probe success of a component against its optimiser steps.

One long pretraining of COMPONENT (``trainer.snapshot_every=EVERY``) writes the weights-only
form every EVERY steps; each snapshot is then probed (``lit-switch probe``, development
stream, ``demos=0``: the pretrained snapshot as it is, the other roles at their pretrained
versions) on each TASK, and the mean success over the subtasks is the curve. Writes
``<out>/learning-curve-<component>.json`` and ``<out>/img/learning-curve-<component>.png``.

    .venv/bin/python scripts/learning_curve.py gcbc --steps 200000 --every 20000 \\
        --tasks task1,task2 --trials 10 -- preset=default paths.mlruns=mlruns-curves

Everything after ``--`` is passed to pretrain and probe (the dataset, the store). A separate
store (``paths.mlruns=...``) keeps the curve's fit from moving ``@pretrained`` of the main one.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")

AGENTS = {"gcbc": ("gcbc", ["gcbc"]), "skill_vae": ("skills", ["fist", "fist_mean", "fist_oracle"])}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("component", choices=sorted(AGENTS))
    ap.add_argument("--steps", type=int, required=True)
    ap.add_argument("--every", type=int, required=True)
    ap.add_argument("--tasks", default="task1")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--out", default="docs")
    ap.add_argument("--skip-fit", action="store_true", help="probe the snapshots of an earlier run of this script")
    a, rest = ap.parse_known_args()
    a.overrides = [x for x in rest if x != "--"]

    from omegaconf import OmegaConf

    from lit_switch.config import load_config
    from lit_switch.pipelines.probe import probe
    from lit_switch.registry.aliases import pretrained_alias
    from lit_switch.registry.store import checkpoints_dir
    from lit_switch.stages.inputs import load_dataset
    from lit_switch.stages.pretrain import run_key
    from lit_switch.stages.resolve import probe_spec, threads_of
    from lit_switch.stages.resolve_fits import check_pretrain, pretrain_spec
    from lit_switch.stages.trainer import set_threads

    comp = a.component
    fit = [*a.overrides, f"components=[{comp}]", f"{comp}.max_steps={a.steps}", f"trainer.snapshot_every={a.every}",
           "trainer.progress_bar=false"]
    cfg = load_config(fit)
    set_threads(threads_of(cfg))
    check_pretrain(cfg)
    cfg = OmegaConf.merge(cfg, {"registry": {"alias": pretrained_alias(cfg)}})
    if not a.skip_fit:
        from lit_switch.stages.pretrain import pretrain

        pretrain(pretrain_spec(load_config(fit)))
    _, tags = load_dataset(pretrain_spec(load_config(fit)).dataset)
    snaps = checkpoints_dir(cfg) / f"{comp}-{run_key(cfg, comp, tags)}" / "snapshots"
    steps = sorted(int(p.name.split("-")[1]) for p in snaps.glob("step-*"))
    if not steps:
        print(f"no snapshots under {snaps}", file=sys.stderr)
        return 2
    role, agents = AGENTS[comp]
    roles = [role] + (["scan_oldvae"] if comp == "skill_vae" else [])
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    saved = out / f"learning-curve-{comp}.json"
    curve: dict = {"component": comp, "steps": steps, "tasks": a.tasks.split(","), "trials": a.trials, "agents": {}}
    if saved.is_file():  # a rerun probes only the snapshots not probed yet (same tasks and trials)
        old = json.loads(saved.read_text())
        if old.get("tasks") == curve["tasks"] and old.get("trials") == a.trials:
            curve["agents"] = old["agents"]
    for step in steps:
        snap = snaps / f"step-{step}"
        for task in curve["tasks"]:
            if any(p["step"] == step for rows in curve["agents"].values() for p in rows.get(task, [])):
                continue
            over = [*a.overrides, f"task={task}", "demos=0", f"agents=[{','.join(agents)}]", "probe.diagnostics=[]",
                    f"trials={a.trials}", *[f"evaluate.models.{r}={snap}" for r in roles], "trainer.progress_bar=false"]
            res = probe(probe_spec(load_config(over)))
            for agent, cells in res["agents"].items():
                row = curve["agents"].setdefault(agent, {}).setdefault(task, [])
                rates = [c["success_rate"] for c in cells.values()]
                row.append({"step": step, "mean_success": sum(rates) / len(rates),
                            "subtasks": {s: c["success_rate"] for s, c in cells.items()}, "run_id": res["run_id"]})
                row.sort(key=lambda p: p["step"])
            saved.write_text(json.dumps(curve, indent=1))
        print(f"step {step}: " + ", ".join(f"{ag} {t} {rows[t][-1]['mean_success']:.2f}"
                                         for ag, rows in curve["agents"].items() for t in rows), file=sys.stderr)
    curve["steps"] = steps
    saved.write_text(json.dumps(curve, indent=1))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.2))
    for agent, rows in curve["agents"].items():
        for task, pts in rows.items():
            ax.plot([p["step"] for p in pts], [100 * p["mean_success"] for p in pts], marker=".", label=f"{agent} {task}")
    ax.set_xlabel(f"{comp} optimiser steps")
    ax.set_ylabel("probe success, mean over subtasks (%)")
    ax.set_ylim(0, 100)
    ax.legend(fontsize=7)
    fig.tight_layout()
    (out / "img").mkdir(exist_ok=True)
    fig.savefig(out / "img" / f"learning-curve-{comp}.png", dpi=110)
    print(json.dumps({"component": comp, "steps": steps,
                      "mean_success": {ag: {t: [p["mean_success"] for p in pts] for t, pts in rows.items()}
                                       for ag, rows in curve["agents"].items()}}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
