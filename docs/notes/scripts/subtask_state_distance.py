"""How far a target demo's states before a subtask lie from every play state the learner has for it.

For each task given, the demo's states from ``--before`` steps before the subtask's reward up to
it, every ``--every`` steps: the distance (max-abs over the 30-d positions view, and over the 7
arm joints alone) to the nearest state of the subtask-local crops that hold that subtask's
reward. A diagnostic of docs/notes/closed-loop.md section 8 (the bottom-burner knob), not an evaluation.

    .venv/bin/python docs/notes/scripts/subtask_state_distance.py --subtask "bottom burner" task1 task3 MW-SC-BB-K

Prints one line per task and as its last line a JSON object.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from lit_switch.config import load_config
from lit_switch.data.store import load_split
from lit_switch.data.trajectory import state_view
from lit_switch.kitchen.tasks import SUBTASKS
from lit_switch.stages.inputs import read_demos
from lit_switch.stages.resolve import inputs_of, output_dir


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--subtask", required=True, choices=SUBTASKS)
    ap.add_argument("--before", type=int, default=30)
    ap.add_argument("--every", type=int, default=10)
    ap.add_argument("tasks", nargs="+", help="task1..task5 or a sequence such as MW-SC-BB-K; key=value: config overrides")
    args, rest = ap.parse_known_args()
    overrides = [a for a in args.tasks if "=" in a] + rest
    args.tasks = [a for a in args.tasks if "=" not in a]
    cfg = load_config(overrides)
    view = str(cfg.data.state_view)
    crops = [t for t in load_split(output_dir(cfg), "subtask_local") if args.subtask in t.reward_steps()]
    play = np.concatenate([state_view(t.observations, view, has_velocities=t.has_velocities) for t in crops])
    out = {}
    for task in args.tasks:
        demos = read_demos(inputs_of(load_config([*overrides, f"task={task}"])))
        demo = demos[0]
        r = demo.reward_steps().get(args.subtask)
        if r is None:
            raise SystemExit(f"{task}'s demo never completes {args.subtask}: pick a task that has it")
        states = state_view(demo.observations, view, has_velocities=demo.has_velocities)
        rows = []
        for i in range(max(0, r - args.before), r + 1, args.every):
            d = np.abs(play - states[i])
            rows.append({"index": i, "state": round(float(d.max(1).min()), 3),
                         "arm": round(float(d[:, :7].max(1).min()), 3)})
        out[task] = {"reward_index": r, "rows": rows}
        print(f"{task}: {args.subtask} reward at {r}; nearest play state (max-abs, rad): "
              + ", ".join(f"{x['index']}: {x['state']} (arm {x['arm']})" for x in rows), flush=True)
    print(json.dumps({"name": "subtask_state_distance", "subtask": args.subtask, "play_states": len(play),
                      "overrides": overrides, "tasks": out}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
