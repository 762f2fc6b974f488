"""Subtask zones of an episode and how often the skills act inside and outside them.

The zone of a subtask the agent completed at step t is [t + pre, t + post] of its Table 6 crop
window (``CROP_WINDOWS``): the stretch the subtask-local dataset holds for it, so the skills
should act inside and GCBC outside (Figure 4's green zones). A subtask never completed has no
zone: its steps count as outside, which is why the share outside is read together with the
reward.
"""

from __future__ import annotations

from lit_switch.kitchen.tasks import CROP_WINDOWS


def zone_mask(episode: dict) -> list[bool]:
    """Per step of ``episode``: inside some completed subtask's crop window."""
    n = int(episode["length"])
    inside = [False] * n
    for subtask, t in episode["completed"]:
        pre, post = CROP_WINDOWS[subtask]
        for i in range(max(0, int(t) + pre), min(n, int(t) + post + 1)):
            inside[i] = True
    return inside


def zone_spans(episode: dict) -> list[tuple[str, int, int]]:
    """(subtask, first step, last step) of each completed subtask's zone."""
    n = int(episode["length"])
    out = []
    for subtask, t in episode["completed"]:
        pre, post = CROP_WINDOWS[subtask]
        out.append((subtask, max(0, int(t) + pre), min(n - 1, int(t) + post)))
    return out


def skill_shares(episodes: list[dict]) -> dict:
    """Skill share of the steps inside and outside the zones, pooled over ``episodes``."""
    counts = {"in": [0, 0], "out": [0, 0]}  # [skill steps, steps]
    for e in episodes:
        policy = e["trace"]["policy"]
        for p, inside in zip(policy, zone_mask(e), strict=False):
            c = counts["in" if inside else "out"]
            c[0] += p == "skill"
            c[1] += 1
    return {k: (s / n if n else None) for k, (s, n) in counts.items()} | {
        "steps_in": counts["in"][1], "steps_out": counts["out"][1]}
