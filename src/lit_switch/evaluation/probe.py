"""The closed-loop probe: each subtask of the target sequence, started from the demo itself.

For subtask k of the demo, the episodes start from the demo's recorded state ``lead`` steps
before its crop window opens (``t_r + pre - lead``; lead 0, the default: the first state of the
subtask's stretch in the subtask-local data, so the probe measures the subtasks and the full
evaluation the transitions), never before the previous subtask's reward, with N(0, ``arm_std``^2) on the
arm joints (``kitchen.starts``); every agent imitates the whole demo as its reference and
succeeds when subtask k completes within ``budget_factor`` x the demo's own steps to it (at
least ``min_budget``). The seeds come from the development stream (``DEV_STREAM``), never the
evaluation stream, so choices made with the probe do not touch the final tables.

``probe.mode=transits`` starts subtask k instead the step after subtask k-1's reward (subtask 1
from the demo's first state): the transit from the previous subtask and the approach, which the
crops removed from the subtask-local data, are inside the trial, and each transit is scored on
its own.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

import numpy as np

from lit_switch.data.crop import Windows, crop_bounds
from lit_switch.data.generation import episode_seed
from lit_switch.data.trajectory import Trajectory
from lit_switch.errors import UserError
from lit_switch.evaluation.envs import KitchenEnvs
from lit_switch.evaluation.metrics import wilson
from lit_switch.evaluation.rollout import run_episodes
from lit_switch.kitchen.starts import Start
from lit_switch.kitchen.tasks import SHORT

DEV_STREAM = 4  # development episodes: seed * 10^7 + 4 * 10^6 + ...; apart from play 0, targets 1, evaluation 2, custom targets 3


def dev_seeds(seed: int, group: int, n: int) -> list[int]:
    """Development-stream episode seeds (group 0: `evaluate.stream=development`, 1+: the probe's subtasks)."""
    return [episode_seed(int(seed), DEV_STREAM, int(group), i) for i in range(int(n))]


@dataclass(frozen=True)
class ProbeStart:
    """Where subtask ``subtask`` is probed: demo step ``start``, its reward at ``reward``, ``budget`` steps."""

    subtask: str
    start: int
    reward: int
    budget: int


def probe_starts(demo: Trajectory, tasks, windows: Windows | None, lead: int, budget_factor: float,
                 min_budget: int, mode: str = "subtasks") -> list[ProbeStart]:
    """One ``ProbeStart`` per subtask of ``tasks`` the demo completes (see the module docstring);
    ``mode="transits"``: each from the step after the previous subtask's reward, the first from the
    demo's first state (``lead`` unread)."""
    steps = demo.reward_steps()
    missing = [t for t in tasks if t not in steps]
    if missing:
        raise UserError(f"the demo does not complete {', '.join(missing)}: the probe needs a demo of the whole sequence")
    out, prev = [], -1
    for t in tasks:
        t_r = steps[t]
        open_at = crop_bounds(t_r, t, len(demo), windows)[0]
        start = prev + 1 if mode == "transits" else max(prev + 1, open_at - int(lead), 0)
        budget = max(int(min_budget), math.ceil(budget_factor * (t_r + 1 - start)))
        out.append(ProbeStart(t, start, t_r, budget))
        prev = t_r
    return out


def demo_start(demo: Trajectory, t: int) -> Start:
    """The recorded state of demo step ``t`` (its MuJoCo state where the recording kept one)."""
    sim = None if demo.sim_state is None else np.asarray(demo.sim_state[t])
    return Start(obs=np.asarray(demo.observations[t], dtype=np.float64), sim=sim, has_velocities=demo.has_velocities)


def run_probe(agents: dict, demo: Trajectory, tasks, starts: list[ProbeStart], *, trials: int, seed: int,
              arm_std: float, workers: int, block: int) -> dict:
    """{agent: {subtask: {success_rate, success_ci95, trials, mean_steps}}} over ``trials`` episodes each.

    ``agents``: name -> built agent. Each subtask's episodes count only that subtask; ``block``:
    trials per block of episodes (``evaluation.envs``).
    """
    budget = max(s.budget for s in starts)
    out: dict[str, dict] = {name: {} for name in agents}
    with KitchenEnvs(tuple(tasks), trials, workers=workers, arm_std=arm_std, max_steps=budget, block=block) as envs:
        for k, ps in enumerate(starts):
            seeds = dev_seeds(seed, k + 1, trials)
            start = [demo_start(demo, ps.start)] * trials
            for name, agent in agents.items():
                t1 = time.perf_counter()
                eps = run_episodes(agent, demo, envs, seeds, ps.budget, starts=start, t0=ps.start, tasks=(ps.subtask,))
                ok = [e.success for e in eps]
                steps = [e.length for e in eps if e.success]
                out[name][ps.subtask] = {"success_rate": float(np.mean(ok)), "success_ci95": list(wilson(sum(ok), trials)),
                                         "trials": trials, "mean_steps": float(np.mean(steps)) if steps else None}
                print(f"  {SHORT[ps.subtask]:>3} {name:<14} {sum(ok):>3}/{trials}  ({time.perf_counter() - t1:.0f} s)",
                      file=sys.stderr)
    return out


def format_probe(result: dict) -> str:
    """Markdown: one row per agent, one column per subtask, success [95% CI]."""
    subs = [s["subtask"] for s in result["starts"]]
    where = ("the step after the previous subtask's reward (transits)" if result.get("mode") == "transits"
             else "the demo's state before each subtask")
    head = (f"probe {result['task']} ({', '.join(result['tasks'])}): {result['trials']} development episodes per cell "
            f"from {where}, arm noise {result['arm_std']} rad")
    rows = ["| agent | " + " | ".join(subs) + " |", "|---|" + "---|" * len(subs)]
    for name, cells in result["agents"].items():
        row = []
        for s in subs:
            c = cells[s]
            lo, hi = c["success_ci95"]
            row.append(f"{100 * c['success_rate']:.0f}% [{100 * lo:.0f}, {100 * hi:.0f}]")
        rows.append(f"| {name} | " + " | ".join(row) + " |")
    where = "; ".join(f"{s['subtask']}: start {s['start']}, reward {s['reward']}, budget {s['budget']}"
                      for s in result["starts"])
    return "\n".join([head, "", *rows, "", f"demo steps: {where}"]) + "\n"


def plot_probe(result: dict, path) -> None:
    """A heat map agent x subtask of success, each cell annotated; saved to ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    subs = [s["subtask"] for s in result["starts"]]
    names = list(result["agents"])
    m = np.array([[result["agents"][a][s]["success_rate"] for s in subs] for a in names])
    fig, ax = plt.subplots(figsize=(1.3 * len(subs) + 2.2, 0.42 * len(names) + 1.2))
    ax.imshow(m, vmin=0, vmax=1, cmap="RdYlGn", aspect="auto")
    for i in range(len(names)):
        for j in range(len(subs)):
            ax.text(j, i, f"{100 * m[i, j]:.0f}", ha="center", va="center", fontsize=8)
    ax.set_xticks(range(len(subs)), subs, fontsize=8)
    ax.set_yticks(range(len(names)), names, fontsize=8)
    ax.set_title(f"probe {result['task']}: success (%) per subtask, {result['trials']} trials", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
