"""Does one-demo skill fine-tuning help the agents that act with the skills? A sweep of the
skill VAE's fine-tuning (epochs over the demo's windows, learning rate, demo share) on the store of
``make all`` (+ ``lit-switch finetune task=taskN`` for the other tasks), judged closed loop on
the **development** stream.

For each setting the skill VAE alone is fine-tuned again from @pretrained on the task's first
demo (``finetune.components=[skill_vae]``; GCBC, BC and the distance keep their fine-tuned
versions) and the skill agents are evaluated with it, from each start mode asked for; setting
``0`` evaluates the pretrained skills (``finetune_skills=false``). At the end the skill VAE
is fine-tuned once more with the config's own settings (Table 7's 500 epochs unless overridden;
reused when the alias already holds them), so the alias ``<task>-1demo-s0`` ends where it
started (the fine-tuning is seeded: the same weights again).

    .venv/bin/python docs/notes/scripts/skill_finetune_sweep.py task=task2 --epochs 0,25,100,500 \
        --starts reset,demo:0.0

Prints one row per setting and start, and as its last line a JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")
BIN = Path(sys.executable).parent / "lit-switch"
AGENTS = "[fist,switch_cls,switch_oldvae,switch_vae]"


def _run(cmd: list[str], *, last_json: bool = False) -> dict | None:
    """Run one lit-switch command (echoed to stderr); with ``last_json`` parse its last stdout line."""
    print("$", " ".join(cmd), file=sys.stderr, flush=True)
    out = subprocess.run(cmd, check=True, stdout=subprocess.PIPE if last_json else None, text=True).stdout
    return json.loads(out.strip().splitlines()[-1]) if last_json else None


def _start(mode: str) -> list[str]:
    """``reset`` | ``demo`` (the config's ``evaluate.start_std``) | ``demo:<sigma>``."""
    if mode == "reset":
        return ["evaluate.start=reset"]
    sigma = mode.partition(":")[2]
    return ["evaluate.start=demo", *([f"evaluate.start_std={float(sigma)}"] if sigma else [])]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--epochs", default="0,50,500", help="comma list; 0 = the pretrained skills")
    ap.add_argument("--lr", default=None, help="finetune.skill_vae.lr for every fine-tuned setting (null: 1e-3)")
    ap.add_argument("--demo-share", default=None,
                    help="finetune.skill_vae.demo_share for every fine-tuned setting (null: the config's, 0.1; 1.0 = the demo alone)")
    ap.add_argument("--starts", default="reset", help="comma list of reset | demo | demo:<sigma>")
    ap.add_argument("--agents", default=AGENTS)
    ap.add_argument("--seeds", type=int, default=20)
    args, overrides = ap.parse_known_args()
    common = [f"agents={args.agents}", f"seeds={args.seeds}", "evaluate.stream=development", "demos=1",
              "evaluate.traces=false", *overrides]
    skill_ft = [str(BIN), "finetune", *common, "finetune.components=[skill_vae]", "finetune.evaluate=false"]
    settings = [f"finetune.skill_vae.{k}={v}" for k, v in (("lr", args.lr), ("demo_share", args.demo_share)) if v]
    rows = []
    for e in [int(x) for x in args.epochs.split(",")]:
        if e > 0:
            _run([*skill_ft, f"finetune.skill_vae.epochs={e}", *settings])
        for start in args.starts.split(","):
            skills = ["finetune_skills=false"] if e == 0 else []
            ev = _run([str(BIN), "evaluate", *common, *skills, *_start(start), "--json"], last_json=True)
            for agent, r in ev["agents"].items():
                rows.append({"epochs": e, "lr": args.lr, "demo_share": args.demo_share, "start": start, "agent": agent,
                             "success": r["success_rate"], "reward": r["mean_reward"],
                             "skill_share": r["skill_share"], "run_id": ev["run_id"]})
                print(f"epochs {e:4d}  {start:9s}  {agent:14s} success {r['success_rate']:.2f}  "
                      f"reward {r['mean_reward']:.2f}  skill share {r['skill_share']:.2f}", flush=True)
    _run(skill_ft)  # the config's own fine-tuning back under the alias
    print(json.dumps({"name": "skill_finetune_sweep", "overrides": overrides, "rows": rows}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
