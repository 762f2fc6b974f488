"""Do an agent's actions depend on the batch they are computed in? (Why evaluation/envs.py
lays the episodes out in blocks that do not depend on the process count.)

Builds each agent from the registered models the config names, acts once on 20 demo states
(plus N(0, 0.01^2) noise) computed as one batch of 20, two of 10, four of 5 and twenty of 1,
on 1 and on 2 torch threads, and prints per agent the largest difference of an action from
the batch-of-1 one-thread result. Nothing is logged.

    .venv/bin/python docs/notes/scripts/batch_bits.py task=task1 demos=1
"""

from __future__ import annotations

import json
import os
import sys

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")

AGENTS = ["gcbc", "fist", "switch_cls", "switch_vae", "switch_oldvae"]
SPLITS = (20, 10, 5, 1)


def main() -> int:
    import numpy as np
    import torch

    from lit_switch.agents.build import build_agent
    from lit_switch.config import load_config
    from lit_switch.evaluation.assemble import assemble, resolve_uris
    from lit_switch.stages.inputs import read_inputs
    from lit_switch.stages.resolve import evaluation_of, inputs_of

    cfg = load_config([f"agents=[{','.join(AGENTS)}]", *sys.argv[1:]])
    ev = evaluation_of(cfg)
    got = read_inputs(inputs_of(cfg))
    demo = got.demos[0]
    models, alphas, view = assemble(ev, resolve_uris(ev.models, ev.roles), demo, got.offline)
    used = {k: v["used"] for k, v in alphas.items()}
    obs = demo.observations[:: max(1, len(demo) // 20)][:20].astype(np.float64)
    obs = obs + np.random.default_rng(0).normal(0, 0.01, obs.shape)
    out = {}
    for agent_name in ev.agents:
        acts = {}
        for threads in (1, 2):
            torch.set_num_threads(threads)
            for split in SPLITS:
                agent = build_agent(str(agent_name), models, ev.agent, used, view)
                parts = []
                for lo in range(0, len(obs), split):
                    agent.reset(demo, list(range(lo, lo + split)))
                    parts.append(agent.act(obs[lo:lo + split]))
                acts[f"{threads}thr/batch{split}"] = np.concatenate(parts)
        ref = acts["1thr/batch1"]
        out[str(agent_name)] = {k: float(np.abs(v - ref).max()) for k, v in acts.items()}
        print(f"{agent_name:<14} " + "  ".join(f"{k} {v:.1e}" for k, v in out[str(agent_name)].items()), file=sys.stderr)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
