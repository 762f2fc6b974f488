"""``lit-switch expert eval``: success of the scripted expert on the 7 subtasks and on chains.

Every episode starts from the perturbed reset of its seed (``kitchen.reset.perturbed_reset``,
std ``arm_std``; the CLI's ``--arm-std``, default ``kitchen.reset.arm_std`` of the config).
Subtask episodes start from reset with one subtask (success: reward step < 280); chain
episodes run 4 subtasks (success: all four reward steps < 280; held: all four objects still
within threshold at step 280). Episodes run in parallel over processes ('spawn' context,
safest with MuJoCo). The last line printed with ``--json`` is one JSON object.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import time

import numpy as np

from lit_switch.errors import UserError
from lit_switch.kitchen.tasks import (
    SHORT,
    SUBTASKS,
    canonical_chains,
    parse_sequence,
    sequence_key,
)


def _run_one(job: tuple) -> tuple[tuple[str, ...], int, dict]:
    """Worker: one episode (tasks, seed, arm_std[, style dict]) -> (tasks, seed, summary)."""
    import warnings

    warnings.filterwarnings("ignore")
    from lit_switch.kitchen.expert import record_episode
    from lit_switch.kitchen.expert.style import Style

    tasks, seed, arm_std, *rest = job
    style = Style(**rest[0]) if rest and rest[0] else None
    rec = record_episode(tasks, seed, arm_std=arm_std, style=style)
    return tasks, seed, {"success": rec.success, "held": rec.held, "length": rec.length,
                         "reward_steps": rec.reward_steps}


def parse_chains(chains: str | None) -> list[tuple[str, ...]]:
    """None -> the 35 canonical 4-chains; 'none' -> []; else ';'-separated chains."""
    if chains is None:
        return canonical_chains(4)
    if chains.strip().lower() == "none":
        return []
    out = [parse_sequence(c) for c in chains.split(";") if c.strip()]
    if not out:
        raise UserError(f"--chains {chains!r} names no chain: give e.g. 'MW-K-BB-HC;MW-K-LS-SC'")
    return out


def _summaries(results: dict, subtask_jobs: list, chains: list) -> dict:
    out: dict = {"subtasks": {}, "chains": {}}
    for task in subtask_jobs:
        rows = results[(task,)]
        steps = [r["reward_steps"][task] for r in rows if task in r["reward_steps"]]
        out["subtasks"][task] = {
            "success_rate": float(np.mean([r["success"] for r in rows])),
            "mean_steps_to_reward": float(np.mean(steps)) if steps else None,
        }
    for chain in chains:
        rows = results[chain]
        ok = [r["length"] for r in rows if r["success"]]
        out["chains"][sequence_key(chain)] = {
            "success_rate": float(np.mean([r["success"] for r in rows])),
            "mean_length": float(np.mean(ok)) if ok else None,
            "held_rate": float(np.mean([r["held"] for r in rows])),
            "max_length": int(max(r["length"] for r in rows)),
        }
    return out


def _fmt(x, spec: str) -> str:
    return "-" if x is None else format(x, spec)


def _table(summary: dict, episodes: int, wall: float) -> str:
    style = summary.get("style") or {}
    lines = [f"expert eval: {episodes} episodes per entry, reset arm_std {summary['arm_std']} rad, action noise "
             f"{style.get('noise', 0.05)}, grasp {style.get('grasp', 'visible')}, push {style.get('push', 'approach')}, "
             f"{wall:.1f} s wall", "",
             f"{'subtask':<16}{'success':>9}{'steps to reward':>17}"]
    for task, s in summary["subtasks"].items():
        lines.append(f"{task:<16}{s['success_rate']:>9.2f}"
                     f"{_fmt(s['mean_steps_to_reward'], '.1f'):>17}")
    if summary["chains"]:
        lines += ["", f"{'chain':<16}{'success':>9}{'held':>7}{'mean L':>8}{'max L':>7}"]
        for key, s in summary["chains"].items():
            short = "-".join(SHORT[t] for t in key.split(","))
            lines.append(f"{short:<16}{s['success_rate']:>9.2f}{s['held_rate']:>7.2f}"
                         f"{_fmt(s['mean_length'], '.1f'):>8}{s['max_length']:>7d}")
    return "\n".join(lines)


def expert_eval(episodes: int, chains: str | None, workers: int, seed: int,
                as_json: bool, arm_std: float | None = None, noise: float = 0.05, grasp: str = "visible",
                push: str = "approach", world: str = "default", world_version: int | None = None) -> dict:
    """Evaluate the expert; print a table (and the JSON summary last); return the summary.

    ``arm_std``: the reset perturbation (rad); None = ``kitchen.reset.DEFAULT_ARM_STD``.
    ``noise``, ``grasp``, ``push``, ``world``: the expert's action noise, grasp and push style, and
    its world and version (``kitchen.expert.style``).
    """
    from lit_switch.kitchen.expert.style import Style

    style = Style(noise=float(noise), grasp=str(grasp), push=str(push), world=str(world),
                  world_version=None if world_version is None else int(world_version)).to_dict()
    if arm_std is None:
        from lit_switch.kitchen.reset import DEFAULT_ARM_STD

        arm_std = DEFAULT_ARM_STD
    if arm_std < 0:
        raise UserError(f"--arm-std {arm_std}: give a std >= 0 (rad; 0 = the env's fixed reset)")
    if episodes < 1:
        raise UserError(f"--episodes {episodes}: give at least 1 episode per entry")
    if workers < 0:
        raise UserError(f"--workers {workers}: give 0 (all cores) or a positive count")
    chain_list = parse_chains(chains)
    arm_std = float(arm_std)
    jobs = [((t,), seed + i, arm_std, style) for t in SUBTASKS for i in range(episodes)]
    jobs += [(c, seed + i, arm_std, style) for c in chain_list for i in range(episodes)]
    n_workers = workers or os.cpu_count() or 1
    results: dict = {}
    t0 = time.time()
    from lit_switch.terminal import progress_bar

    bar = progress_bar(len(jobs), "expert eval", "ep")
    if n_workers == 1:
        it = map(_run_one, jobs)
        for tasks, s, r in it:
            results.setdefault(tasks, []).append((s, r))
            bar.update()
    else:
        ctx = mp.get_context("spawn")
        with ctx.Pool(n_workers) as pool:
            for tasks, s, r in pool.imap_unordered(_run_one, jobs, chunksize=1):
                results.setdefault(tasks, []).append((s, r))
                bar.update()
    bar.close()
    wall = time.time() - t0
    ordered = {k: [r for _, r in sorted(v, key=lambda x: x[0])] for k, v in results.items()}
    summary = {"arm_std": arm_std, "style": style, **_summaries(ordered, list(SUBTASKS), chain_list)}
    print(_table(summary, episodes, wall))
    if as_json:
        print(json.dumps(summary))
    return summary
