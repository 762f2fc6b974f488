"""Per-split statistics of a dataset (what ``lit-switch data stats`` prints).

For subtask_local the paper reports 2245 crops, 92k of 130k play steps kept, about 30% removed
(Sec. 4.2): ``kept_steps`` is the sum of crop lengths and ``removed_share`` = 1 - kept / play
steps, the same arithmetic; ``uncovered_share`` is the share of play steps inside no crop
(crops of neighbouring subtasks overlap, so it is larger).
"""

from __future__ import annotations

from collections import Counter

import numpy as np

from lit_switch.data.trajectory import Trajectory
from lit_switch.kitchen.tasks import SUBTASKS


def split_stats(trajs: list[Trajectory]) -> dict:
    """Trajectories, steps, mean length, rewarded-subtask counts and distinct subtask sets."""
    lengths = np.array([len(t) for t in trajs])
    counts = Counter()
    for t in trajs:
        counts.update(s for s in t.reward_steps() if s in t.tasks)
    sets = Counter(",".join(sorted(t.tasks, key=SUBTASKS.index)) for t in trajs)
    return {
        "trajectories": len(trajs),
        "steps": int(lengths.sum()) if len(trajs) else 0,
        "mean_length": round(float(lengths.mean()), 2) if len(trajs) else 0.0,
        "subtask_counts": {s: counts[s] for s in SUBTASKS if counts[s]},
        "distinct_sets": len(sets),
        "sets": dict(sorted(sets.items())),
    }


def crop_stats(play: list[Trajectory], crops: list[Trajectory]) -> dict:
    """Crops, kept steps and the removed / uncovered share of the play transitions."""
    play_steps = sum(len(t) for t in play)
    kept = sum(len(c) for c in crops)
    covered = [np.zeros(len(t), dtype=bool) for t in play]
    for c in crops:
        parent, offset = c.meta.get("parent"), c.meta.get("offset")
        if parent is not None and offset is not None:
            covered[parent][offset : offset + len(c)] = True
    n_cov = int(sum(m.sum() for m in covered))
    return {
        "crops": len(crops),
        "kept_steps": kept,
        "play_steps": play_steps,
        "removed_share": round(1 - kept / play_steps, 4) if play_steps else 0.0,
        "uncovered_share": round(1 - n_cov / play_steps, 4) if play_steps else 0.0,
    }


def reward_timing(play: list[Trajectory]) -> dict[str, list[int]]:
    """Per subtask, the reward step in every play demo that did it (for the timing plot)."""
    out: dict[str, list[int]] = {s: [] for s in SUBTASKS}
    for t in play:
        for s, step in t.reward_steps().items():
            if s in t.tasks:
                out[s].append(step)
    return out
