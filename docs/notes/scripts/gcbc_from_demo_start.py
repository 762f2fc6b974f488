"""GCBC in closed loop from the target demo's exact first state (no arm noise): where it leaves the demo.

One episode of the ``gcbc`` agent (retrieval and goal as in the evaluation) with a registered
GCBC version, started at the demo's recorded first state. Every ``--every`` steps: the retrieved
demo index, how far the arm (7 joints, rad) is from the demo's state at that index, the fingers,
and GCBC's action there against its action on the demo's own state at the same time step.
``--demo-grip``: the two finger commands are the demo's at the same time step (GCBC moves the
arm only), to test whether the gripper is what keeps it off the demo's path.
A diagnostic of the unseen orders (docs/imitation.md, "What stops GCBC on the unseen orders"),
not an evaluation: one episode, the development stream's first seed.

    .venv/bin/python docs/notes/scripts/gcbc_from_demo_start.py --gcbc models:/lit-switch-gcbc/8 task=SC-LS-K-MW

Prints one line per sampled step and as its last line a JSON object.
"""

from __future__ import annotations

import argparse
import json
import os

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from lit_switch.agents.build import build_agent  # noqa: E402
from lit_switch.config import load_config  # noqa: E402
from lit_switch.data.trajectory import state_view  # noqa: E402
from lit_switch.evaluation.callback import eval_seeds  # noqa: E402
from lit_switch.evaluation.envs import KitchenEnvs  # noqa: E402
from lit_switch.evaluation.probe import demo_start  # noqa: E402
from lit_switch.evaluation.rollout import run_episodes  # noqa: E402
from lit_switch.registry.load import load_component  # noqa: E402
from lit_switch.stages.inputs import read_demos  # noqa: E402
from lit_switch.stages.resolve import inputs_of  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gcbc", required=True, help="models:/lit-switch-gcbc/N")
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--every", type=int, default=4)
    ap.add_argument("--demo-grip", action="store_true", help="finger commands from the demo at the same step")
    args, overrides = ap.parse_known_args()
    cfg = load_config(overrides)
    spec = inputs_of(cfg)
    tasks, demos = spec.tasks, read_demos(spec)  # the demo only: GCBC's retrieval needs no offline data
    demo = demos[0]
    gcbc = load_component(args.gcbc, cfg=cfg)
    gcbc.eval()
    agent = build_agent("gcbc", {"gcbc": gcbc}, cfg, {}, str(cfg.data.state_view))
    if args.demo_grip:
        act = agent._act

        def with_demo_grip(states):
            step = act(states)
            step.actions[:, 7:] = agent.demo_actions[min(agent.t, len(agent.demo_actions) - 1), 7:]
            return step

        agent._act = with_demo_grip
    seed = eval_seeds(cfg.evaluate.seed, 1, "development")[0]
    with KitchenEnvs(tasks, 1, workers=1, arm_std=0.0, max_steps=args.steps) as envs:
        ep = run_episodes(agent, demo, envs, [seed], args.steps, keep=1, starts=[demo_start(demo, 0)])[0]
    closed = ep.positions  # (steps + 1, 30): 9 robot + 21 object qpos
    ref = state_view(demo.observations, "positions", has_velocities=demo.has_velocities)
    index = np.asarray(agent.traces[0].to_dict()["index"])
    H, last = int(cfg.retrieval.horizon), len(ref) - 1
    rows = []
    with torch.no_grad():
        for t in range(0, min(args.steps, len(index)), args.every):
            i = int(index[t])
            goal = torch.as_tensor(ref[min(i + H, last)])[None]
            a_closed = gcbc.act(torch.as_tensor(closed[t], dtype=torch.float32)[None], goal)[0].numpy()
            tt = min(t, last - 1)
            a_demo = gcbc.act(torch.as_tensor(ref[tt])[None], torch.as_tensor(ref[min(tt + H, last)])[None])[0].numpy()
            row = {"t": t, "index": i, "arm_from_indexed": float(np.abs(closed[t, :7] - ref[i, :7]).max()),
                   "fingers": float(closed[t, 7]), "demo_fingers": float(ref[tt, 7]),
                   "action": a_closed.round(2).tolist(), "action_on_demo": a_demo.round(2).tolist(),
                   "demo_action": demo.actions[tt].round(2).tolist()}
            rows.append(row)
            print(f"t={t:3d} index {i:3d}  arm off its demo state {row['arm_from_indexed']:.3f} rad  fingers "
                  f"{row['fingers']:.3f} (demo {row['demo_fingers']:.3f})  |a| {np.abs(a_closed[:7]).max():.2f} "
                  f"(on the demo's state {np.abs(a_demo[:7]).max():.2f}, demo {np.abs(demo.actions[tt][:7]).max():.2f})"
                  f"  grip {a_closed[7]:+.0f} (demo {demo.actions[tt][7]:+.0f})", flush=True)
    done = [name for name, _ in ep.completed]
    print(json.dumps({"name": "gcbc_from_demo_start", "gcbc": args.gcbc, "demo_grip": args.demo_grip,
                      "overrides": overrides, "seed": seed,
                      "completed": done, "furthest_index": int(index.max()), "rows": rows}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
