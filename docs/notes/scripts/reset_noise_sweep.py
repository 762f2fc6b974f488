"""Sweep the reset perturbation (kitchen.reset.arm_std): open-loop replay against the expert.

For each std and each of the 5 target tasks (kitchen.tasks.TARGET_TASKS):

(a) open-loop replay: the first target demo is recorded with the expert at that std, as
    ``data generate`` would (target stream: the first successful attempt of seeds
    episode_seed(seed, 1, task_index, a), a = 0, 1, ...); its actions are then replayed from
    ``--replays`` resets perturbed with evaluation-like seeds episode_seed(seed, 2, task_index, k)
    (stream 2, disjoint from play and targets); counted: all 4 subtasks within 280 steps, and
    the mean number of the task's 4 subtasks done within 280 steps;
(b) the expert itself on the same task from ``--expert-episodes`` of those evaluation resets
    (success = all 4 reward steps < 280).

Prints a table and, last, one JSON line. Example (the run in docs/data.md):

    .venv/bin/python docs/notes/scripts/reset_noise_sweep.py --stds 0 0.025 0.05 0.075 0.1 \\
        --replays 5 --expert-episodes 5 --workers 1
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import time
import warnings

import numpy as np

EVAL_STREAM = 2  # a seed stream no dataset uses (0 play, 1 targets)
HORIZON = 280


def _replay(tasks, actions, seed: int, arm_std: float) -> int:
    """Subtasks of ``tasks`` completed within HORIZON steps replaying ``actions`` open-loop."""
    from lit_switch.kitchen.expert.episode import _env_for
    from lit_switch.kitchen.reset import perturbed_reset

    env = _env_for(tuple(tasks), 320)
    perturbed_reset(env, seed, arm_std)
    done: set[str] = set()
    for a in actions[:HORIZON]:
        _, _, _, _, info = env.step(np.asarray(a, dtype=np.float32))
        done.update(info["step_task_completions"])
    return len(done & set(tasks))


def _cell(job):
    """One (std, task): record the demo, replay it, run the expert; a dict of counts."""
    warnings.filterwarnings("ignore")
    from lit_switch.data.generation import TARGET_STREAM, episode_seed
    from lit_switch.kitchen.expert import record_episode

    std, name, tasks, index, seed, replays, expert_eps = job
    demo = None
    for a in range(50):
        s = episode_seed(seed, TARGET_STREAM, index, a)
        rec = record_episode(tasks, s, arm_std=std)
        if rec.success:
            demo = (s, rec)
            break
    if demo is None:
        raise RuntimeError(f"no successful {name} demo at arm_std={std} in 50 attempts")
    eval_seeds = [episode_seed(seed, EVAL_STREAM, index, k) for k in range(max(replays, expert_eps))]
    done = [_replay(tasks, demo[1].actions, s, std) for s in eval_seeds[:replays]]
    expert = [record_episode(tasks, s, arm_std=std).success for s in eval_seeds[:expert_eps]]
    return {"std": std, "task": name, "demo_seed": demo[0], "demo_attempts": a + 1,
            "replay_done": done, "expert_success": [bool(x) for x in expert]}


def main(argv=None) -> dict:
    from lit_switch.kitchen.tasks import TARGET_TASKS

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--stds", type=float, nargs="+", default=[0.0, 0.025, 0.05, 0.075, 0.1])
    p.add_argument("--replays", type=int, default=5, help="open-loop replays per task and std")
    p.add_argument("--expert-episodes", type=int, default=5, help="expert episodes per task and std")
    p.add_argument("--seed", type=int, default=0, help="the dataset seed the demo seeds come from")
    p.add_argument("--workers", type=int, default=1, help="processes (cells run in parallel)")
    args = p.parse_args(argv)

    jobs = [(std, name, tasks, i + 1, args.seed, args.replays, args.expert_episodes)
            for std in args.stds for i, (name, tasks) in enumerate(TARGET_TASKS.items())]
    t0 = time.time()
    if args.workers > 1:
        with mp.get_context("spawn").Pool(args.workers) as pool:
            cells = pool.map(_cell, jobs, chunksize=1)
    else:
        cells = [_cell(j) for j in jobs]
    wall = time.time() - t0

    rows = []
    for std in args.stds:
        mine = [c for c in cells if c["std"] == std]
        done = np.array([d for c in mine for d in c["replay_done"]])
        exp = np.array([e for c in mine for e in c["expert_success"]])
        rows.append({"arm_std": std, "replays": int(done.size),
                     "replay_all4": float(np.mean(done == 4)) if done.size else None,
                     "replay_mean_subtasks": float(done.mean()) if done.size else None,
                     "expert_episodes": int(exp.size),
                     "expert_success": float(exp.mean()) if exp.size else None,
                     "per_task": {c["task"]: {"replay_done": c["replay_done"],
                                              "expert_success": c["expert_success"],
                                              "demo_seed": c["demo_seed"]} for c in mine}})

    print(f"reset noise sweep: {args.replays} replays and {args.expert_episodes} expert episodes "
          f"per target task and std, 5 tasks, {wall:.0f} s wall, {args.workers} worker(s)\n")
    print(f"{'arm_std':>8} {'replay all-4':>13} {'replay subtasks/4':>18} {'expert all-4':>13}   "
          "replay subtasks per task (task1..5)")
    for r in rows:
        per = "  ".join("".join(str(d) for d in v["replay_done"]) for v in r["per_task"].values())
        print(f"{r['arm_std']:>8.3f} {r['replay_all4']:>13.2f} {r['replay_mean_subtasks']:>18.2f} "
              f"{r['expert_success']:>13.2f}   {per}")
    out = {"name": "reset_noise_sweep", "seconds": round(wall, 1), "rows": rows}
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
