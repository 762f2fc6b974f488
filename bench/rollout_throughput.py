"""Benchmark: env steps/s of evaluation with each agent in the loop vs the same envs with random actions.

For every agent (replay, bc, gcbc, fist, switch_cls, switch_vae, switch_oldvae) the rollout loop
of ``lit-switch evaluate`` (``evaluation.rollout.run_episodes`` over ``evaluation.envs.KitchenEnvs``:
perturbed resets, one batched forward pass per step) against the same envs stepped with
uniform random actions (the no-agent baseline), on one core (``workers=1``, ``--envs`` envs in
this process) and on all cores (``workers=cores``, ``cores x --envs`` envs). Also timed on all
cores: gymnasium's ``AsyncVectorEnv`` with random actions, the alternative to our pipe pool.
The agents' nets have the default preset's sizes with seeded random weights (their cost, not
their skill, is what is measured), so no registry is needed; the demo is a recorded expert demo
of task1. Episodes never end early (``--steps`` per episode, all envs active).

Prints a table and, as the LAST line, one JSON object: name, value (slowest agent's steps/s on
one core), baseline (random actions, one core), ratio (the smallest agent/random ratio on one
core), target (0.7), per-agent ratios on 1 and all cores, scaling (all cores / one core, random
actions and slowest agent), and the AsyncVectorEnv figure.

    .venv/bin/python bench/rollout_throughput.py [--envs 4] [--steps 60]
"""

from __future__ import annotations

import argparse
import json
import os
import time
import warnings

warnings.filterwarnings("ignore")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from lit_switch.agents.build import AGENTS, build_agent  # noqa: E402
from lit_switch.components import BC, GCBC, Classifier, Distance, SkillVAE  # noqa: E402
from lit_switch.config import load_config  # noqa: E402
from lit_switch.data.generation import record_to_trajectory  # noqa: E402
from lit_switch.evaluation.callback import eval_seeds  # noqa: E402
from lit_switch.evaluation.envs import KitchenEnvs  # noqa: E402
from lit_switch.evaluation.rollout import run_episodes  # noqa: E402
from lit_switch.kitchen.tasks import TARGET_TASKS  # noqa: E402

TARGET = 0.7


def models(cfg) -> dict:
    torch.manual_seed(0)
    v = cfg.skill_vae
    vae = SkillVAE(30, z_dim=v.z_dim, horizon=v.horizon, hidden=v.hidden, decoder_layers=v.decoder_layers,
                   prior_layers=v.prior_layers)
    m = {"skills": vae, "scan_vae": vae, "scan_oldvae": vae, "distance": Distance(30),
         "gcbc": GCBC(30), "bc": BC(30), "classifier": Classifier(30)}
    for x in m.values():
        x.eval()
    return m


class RandomAgent:
    """The baseline: uniform random actions, same reset and loop."""

    name = "random"

    def __init__(self):
        self.traces = []

    def reset(self, demo, seeds):
        self.rng = np.random.default_rng(0)
        self.n = len(seeds)
        from lit_switch.agents.base import Trace

        self.traces = [Trace() for _ in seeds]

    def act(self, obs):
        for tr in self.traces:
            tr.add("random", np.nan, -1, -1)
        return self.rng.uniform(-1, 1, (self.n, 9))


def timed(agent, demo, envs, seeds, steps) -> float:
    """Env steps per second of one batch of episodes (reset excluded)."""
    envs.reset(seeds)  # warm the envs (first reset builds MuJoCo data caches)
    t0 = time.perf_counter()
    run_episodes(agent, demo, envs, seeds, max_steps=steps)
    return len(seeds) * steps / (time.perf_counter() - t0)


def async_vector(tasks, n: int, workers: int, steps: int) -> float:
    import gymnasium as gym

    from lit_switch.kitchen.env import make_env

    vec = gym.vector.AsyncVectorEnv([lambda: make_env(tasks, max_episode_steps=steps + 5) for _ in range(n)],
                                    context="forkserver")
    try:
        vec.reset(seed=0)
        rng = np.random.default_rng(0)
        t0 = time.perf_counter()
        for _ in range(steps):
            vec.step(rng.uniform(-1, 1, (n, 9)))
        return n * steps / (time.perf_counter() - t0)
    finally:
        vec.close()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--envs", type=int, default=4, help="envs per core")
    p.add_argument("--steps", type=int, default=60, help="steps per episode")
    args = p.parse_args()
    torch.set_num_threads(1)
    cfg = load_config(["fist.replan_every=2"])
    tasks = TARGET_TASKS["task1"]
    from lit_switch.kitchen.expert import record_episode

    demo = record_to_trajectory(record_episode(tasks, 1_000_000, max_steps=320, arm_std=float(cfg.kitchen.reset.arm_std)), "targets")
    m = models(cfg)
    cores = os.cpu_count() or 1
    agents = {n: build_agent(n, m, cfg, {"switch_vae": 1.0, "switch_oldvae": 1.0}) for n in AGENTS}
    rows: dict[str, dict[str, float]] = {}
    for workers in (1, cores):
        n = args.envs * workers
        seeds = eval_seeds(0, n)
        with KitchenEnvs(tasks, n, workers=workers, arm_std=float(cfg.kitchen.reset.arm_std), max_steps=args.steps) as envs:
            key = f"{workers}core"
            rows.setdefault("random", {})[key] = timed(RandomAgent(), demo, envs, seeds, args.steps)
            for name, agent in agents.items():
                rows.setdefault(name, {})[key] = timed(agent, demo, envs, seeds, args.steps)
            rows["random"][key + "_again"] = timed(RandomAgent(), demo, envs, seeds, args.steps)
    one, allc = "1core", f"{cores}core"
    base1 = 0.5 * (rows["random"][one] + rows["random"][one + "_again"])
    basen = 0.5 * (rows["random"][allc] + rows["random"][allc + "_again"])
    asyncv = async_vector(tasks, args.envs * cores, cores, args.steps)
    print(f"{'agent':<14} {'steps/s 1 core':>15} {'ratio':>6} {f'steps/s {cores} cores':>17} {'ratio':>6}")
    ratios1, ratiosn = {}, {}
    for name in ("random", *AGENTS):
        r = rows[name]
        ratios1[name], ratiosn[name] = r[one] / base1, r[allc] / basen
        print(f"{name:<14} {r[one]:>15.0f} {ratios1[name]:>6.2f} {r[allc]:>17.0f} {ratiosn[name]:>6.2f}")
    print(f"gymnasium AsyncVectorEnv, random actions, {cores} workers: {asyncv:.0f} steps/s (ours {basen:.0f})")
    slow = min(AGENTS, key=lambda a: rows[a][one])
    out = {"name": "rollout_throughput", "unit": "env steps/s", "value": round(rows[slow][one], 1),
           "baseline": round(base1, 1), "ratio": round(min(ratios1[a] for a in AGENTS), 3), "target": TARGET,
           "slowest_agent": slow, "ratio_1core": {a: round(ratios1[a], 3) for a in AGENTS},
           f"ratio_{cores}core": {a: round(ratiosn[a], 3) for a in AGENTS},
           "scaling_random": round(basen / base1, 2), "scaling_slowest": round(rows[slow][allc] / rows[slow][one], 2),
           "cores": cores, "async_vector_env": round(asyncv, 1), "envs_per_core": args.envs, "steps": args.steps}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
