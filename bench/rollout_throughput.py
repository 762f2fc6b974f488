"""Benchmark: env steps/s of evaluation with each agent in the loop vs the same envs with random actions.

For every agent (replay, nn, bc, gcbc, fist, switch_cls, switch_vae, switch_oldvae), the rollout of
``lit-switch evaluate`` (``evaluation.rollout.run_episodes`` over ``evaluation.envs.KitchenEnvs``:
perturbed resets, one batched forward pass per block of envs and step) against the same call
with a random-action agent (uniform actions, each env its own seeded stream, no forward pass:
the no-agent baseline), on one core (``workers=1``, ``--envs`` envs in this process) and on all
cores (``workers=cores``, ``cores x --envs`` envs, each worker playing its block with its own
copy of the agent). The agents' nets have the default preset's sizes with seeded random
weights (their cost, not their skill, is measured), so no registry is needed; the demo is a
recorded expert demo of task1. Episodes never end early (``--steps`` per episode, all envs
active). Each of the ``--repeats`` rounds runs the random agent, every agent and the random
agent again, one core then all cores; a figure is the mean over rounds. Each run is timed by
wall time and by its critical path: the largest CPU time any one process spent in it (see
``timed``), the figure that survives a machine other sessions load.

Also on all cores, random actions sent step by step from this process, alternating in each round:
our pool (``KitchenEnvs.step``, one process per block of envs) against Gymnasium's
``AsyncVectorEnv`` (one process per env) over the same ``EpisodeStart``-wrapped envs
(``kitchen.episode_start.vector_env``). With ``--parent``, also each agent in this process with
the workers' envs stepped step by step (the design before the agents moved into the workers).

Prints tables and, as the LAST line, one JSON object: name, value (slowest agent's steps/s on all
cores), baseline (the random agent on all cores), ratio (smallest agent/random ratio on all
cores), target (0.8); scaling (steps/s of the whole evaluation, all agents, all cores / one core;
target 1.7), the smallest one-core ratio (target 0.7), all by wall time; then ``wall`` and
``critical_path``, each with every agent's means, ratios and scalings; the two pools'
step-by-step figures (mean, min, max, runs), each agent's pickled size and pickling time, and
the CPU time of one ``act`` for 1 env, a block and two blocks.

    .venv/bin/python bench/rollout_throughput.py [--envs 4] [--steps 60] [--repeats 3] [--parent]
"""

from __future__ import annotations

import argparse
import json
import os
import pickle
import statistics
import time
import warnings

warnings.filterwarnings("ignore")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from lit_switch.agents.base import Trace  # noqa: E402
from lit_switch.agents.build import AGENTS, build_agent  # noqa: E402
from lit_switch.components import BC, GCBC, Classifier, Distance, SkillVAE  # noqa: E402
from lit_switch.config import load_config  # noqa: E402
from lit_switch.data.generation import record_to_trajectory  # noqa: E402
from lit_switch.evaluation.callback import eval_seeds  # noqa: E402
from lit_switch.evaluation.envs import KitchenEnvs  # noqa: E402
from lit_switch.evaluation.episode import play  # noqa: E402
from lit_switch.evaluation.rollout import run_episodes  # noqa: E402
from lit_switch.kitchen.episode_start import vector_env  # noqa: E402
from lit_switch.kitchen.tasks import TARGET_TASKS  # noqa: E402
from lit_switch.stages.resolve import agent_settings  # noqa: E402

TARGET = 0.8  # agent / random on all cores
TARGET_SCALING = 1.7  # whole evaluation, all cores / one core (2 cores)
TARGET_1CORE = 0.7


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
    """The baseline: uniform random actions, each env its own stream (the agents' contract), so
    it plays in the env workers like any agent, at no cost of its own."""

    name = "random"

    def __init__(self):
        self.traces = []

    def reset(self, demo, seeds, t0: int = 0):
        self.rngs = [np.random.default_rng([int(s), 0xBE]) for s in seeds]
        self.traces = [Trace() for _ in seeds]

    def act(self, obs):
        for tr in self.traces:
            tr.add("random", np.nan, -1, -1)
        return np.stack([r.uniform(-1, 1, 9) for r in self.rngs])


def cpu_seconds(pid: int) -> float:
    """CPU time (user + system) of process ``pid`` so far, from /proc (Linux)."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def timed(agent, demo, envs, seeds, steps) -> tuple[float, float]:
    """(wall, critical-path) env steps per second of one ``run_episodes`` call (shipping the
    agent, resets and episodes). The second divides by the largest CPU time any one process
    (this one, each env worker) spent in the call: the rate if every process had a core of its
    own, since the workers do not wait on one another within a call. On a machine that others
    load it is the figure that still says how the work spreads: Linux shares a busy machine's
    CPU between sessions (autogroups), so a session's second process gets no more wall time."""
    pids = [p.pid for p in envs.procs]
    c0, w0, t0 = time.process_time(), [cpu_seconds(p) for p in pids], time.perf_counter()
    run_episodes(agent, demo, envs, seeds, max_steps=steps)
    wall = time.perf_counter() - t0
    busiest = max([time.process_time() - c0] + [cpu_seconds(p) - w for p, w in zip(pids, w0, strict=True)])
    n = len(seeds) * steps
    return n / wall, n / max(busiest, 1e-3)


def stepped(envs, seeds, steps: int, vector: bool) -> float:
    """Env steps/s of random actions sent step by step from this process (reset excluded)."""
    n = len(seeds)
    if vector:
        envs.reset(seed=list(seeds), options={"starts": [None] * n})
    else:
        envs.reset(seeds)
    rng = np.random.default_rng(0)
    t0 = time.perf_counter()
    for _ in range(steps):
        envs.step(rng.uniform(-1, 1, (n, 9)))
    return n * steps / (time.perf_counter() - t0)


def act_cpu_ms(agent, demo, n: int, calls: int = 50) -> float:
    """CPU ms of one ``agent.act`` on ``n`` envs (the demo's first states): what a forward pass
    costs for one env against a block, the reason the agents play in blocks."""
    obs = np.repeat(demo.observations[:1], n, axis=0)
    agent.reset(demo, list(range(n)))
    agent.act(obs)
    t0 = time.process_time()
    for _ in range(calls):
        agent.act(obs)
    return round(1e3 * (time.process_time() - t0) / calls, 3)


def spread(xs: list[float]) -> dict:
    return {"mean": round(statistics.fmean(xs), 1), "min": round(min(xs), 1), "max": round(max(xs), 1),
            "runs": [round(x, 1) for x in xs]}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--envs", type=int, default=4, help="envs per core")
    p.add_argument("--steps", type=int, default=60, help="steps per episode")
    p.add_argument("--repeats", type=int, default=3, help="rounds (figures are means over them)")
    p.add_argument("--parent", action="store_true",
                   help="also time the agents in this process, stepping the workers' envs step by step (the old way)")
    args = p.parse_args()
    torch.set_num_threads(1)
    cfg = load_config(["fist.replan_every=2"])
    tasks = TARGET_TASKS["task1"]
    arm_std = float(cfg.kitchen.reset.arm_std)
    from lit_switch.kitchen.expert import record_episode

    demo = record_to_trajectory(record_episode(tasks, 1_000_000, max_steps=320, arm_std=arm_std), "targets")
    m = models(cfg)
    cores = os.cpu_count() or 1
    agents = {n: build_agent(n, m, agent_settings(cfg), {"switch_vae": 1.0, "switch_oldvae": 1.0}) for n in AGENTS}
    shipped = {}
    for name, agent in agents.items():
        t0 = time.perf_counter()
        blob = pickle.dumps((agent, demo))
        shipped[name] = {"bytes": len(blob), "pickle_ms": round(1e3 * (time.perf_counter() - t0), 1)}
    act_ms = {name: {b: act_cpu_ms(agent, demo, b) for b in (1, args.envs, 2 * args.envs)} for name, agent in agents.items()}
    one, allc = "1core", f"{cores}core"
    rows: dict[str, dict[str, list[float]]] = {}  # agent -> setting -> wall steps/s per run
    paths: dict[str, dict[str, list[float]]] = {}  # the same, critical path (CPU time)
    pools: dict[str, list[float]] = {"ours": [], "async_vector_env": []}
    old: dict[str, list[float]] = {}  # --parent: agent in this process, wall steps/s on all cores
    n_all = args.envs * cores
    with KitchenEnvs(tasks, args.envs, workers=1, arm_std=arm_std, max_steps=args.steps, block=args.envs) as local, \
            KitchenEnvs(tasks, n_all, workers=cores, arm_std=arm_std, max_steps=args.steps,
                        block=args.envs) as pool:
        vec = vector_env(tasks, n_all, arm_std, args.steps)
        try:
            for r in range(args.repeats):
                for key, envs in ((one, local), (allc, pool)):
                    seeds = eval_seeds(r, envs.n)
                    for name, agent in (("random", RandomAgent()), *agents.items(), ("random", RandomAgent())):
                        wall, path = timed(agent, demo, envs, seeds, args.steps)
                        rows.setdefault(name, {}).setdefault(key, []).append(wall)
                        paths.setdefault(name, {}).setdefault(key, []).append(path)
                seeds = eval_seeds(r, n_all)
                for name, agent in agents.items() if args.parent else ():
                    t0 = time.perf_counter()
                    play(agent, demo, pool, seeds, args.steps, 0, None, 0, tuple(tasks))
                    old.setdefault(name, []).append(n_all * args.steps / (time.perf_counter() - t0))
                order = [("ours", pool, False), ("async_vector_env", vec, True)]
                for label, envs, vector in order if r % 2 == 0 else order[::-1]:
                    pools[label].append(stepped(envs, seeds, args.steps, vector))
        finally:
            vec.close()
    fig = {"wall": figures(rows, one, allc), "critical_path": figures(paths, one, allc)}
    for label, f in fig.items():
        print(f"{label} steps/s")
        print(f"{'agent':<14} {'1 core':>9} {'ratio':>6} {f'{cores} cores':>9} {'ratio':>6} {'scaling':>8}")
        for name in ("random", *AGENTS):
            r1, rn = f["ratio_1core"].get(name, 1.0), f["ratio"].get(name, 1.0)
            print(f"{name:<14} {f['mean'][name][one]:>9.0f} {r1:>6.2f} {f['mean'][name][allc]:>9.0f} {rn:>6.2f} "
                  f"{f['scaling_per_agent'][name]:>8.2f}")
        print(f"whole evaluation (all agents): {f['whole'][one]:.0f} steps/s on 1 core, {f['whole'][allc]:.0f} on "
              f"{cores}: {f['scaling']:.2f}x (target {TARGET_SCALING})")
    print(f"random actions step by step from this process, {n_all} envs on {cores} cores, {args.repeats} runs each:")
    for label, xs in pools.items():
        s = spread(xs)
        print(f"  {label:<17} mean {s['mean']:.0f} steps/s  (min {s['min']:.0f}, max {s['max']:.0f})")
    print(f"CPU ms per act, 1 / {args.envs} / {2 * args.envs} envs: "
          + ", ".join(f"{a} " + " / ".join(f"{v:.2f}" for v in t.values()) for a, t in act_ms.items()))
    if old:
        print(f"agents in this process, the workers' envs stepped step by step (the old way), {cores} cores, wall:")
        print("  " + ", ".join(f"{a} {statistics.fmean(v):.0f}" for a, v in old.items()) + " steps/s")
    w = fig["wall"]
    slow = min(AGENTS, key=lambda a: w["mean"][a][allc])
    out = {"name": "rollout_throughput", "unit": "env steps/s (wall)", "value": round(w["mean"][slow][allc], 1),
           "baseline": round(w["mean"]["random"][allc], 1), "ratio": w["ratio_min"], "target": TARGET,
           "slowest_agent": slow, "scaling": w["scaling"], "scaling_target": TARGET_SCALING,
           "ratio_1core_min": w["ratio_1core_min"], "target_1core": TARGET_1CORE,
           "wall": w, "critical_path": fig["critical_path"],
           "step_by_step": {k: spread(v) for k, v in pools.items()}, "shipped": shipped,
           "agent_in_parent": {a: spread(v) for a, v in old.items()}, "act_cpu_ms": act_ms,
           "cores": cores, "envs_per_core": args.envs, "steps": args.steps, "repeats": args.repeats}
    print(json.dumps(out))


def figures(runs: dict, one: str, allc: str) -> dict:
    """Means over the runs, each agent's ratio to the random agent (one core, all cores), the
    scaling all cores / one core per agent and of the whole evaluation (every agent's episodes
    one after another: total steps / total time)."""
    mean = {name: {k: statistics.fmean(v) for k, v in r.items()} for name, r in runs.items()}
    ratio = {a: mean[a][allc] / mean["random"][allc] for a in AGENTS}
    ratio1 = {a: mean[a][one] / mean["random"][one] for a in AGENTS}
    whole = {k: len(AGENTS) / sum(1.0 / mean[a][k] for a in AGENTS) for k in (one, allc)}

    def r3(d: dict) -> dict:
        return {k: round(v, 3) for k, v in d.items()}

    return {"mean": {a: {k: round(v, 1) for k, v in r.items()} for a, r in mean.items()},
            "ratio": r3(ratio), "ratio_min": round(min(ratio.values()), 3),
            "ratio_1core": r3(ratio1), "ratio_1core_min": round(min(ratio1.values()), 3),
            "scaling_per_agent": {a: round(mean[a][allc] / mean[a][one], 2) for a in mean},
            "whole": {k: round(v, 1) for k, v in whole.items()}, "scaling": round(whole[allc] / whole[one], 2)}


if __name__ == "__main__":
    main()
