"""The realism criteria: how close a world's data comes to the paper's human teleoperation data.

Fixed from the paper's description of its data (Sec. 4.2, Table 6, App. B), before any agent
ran in the human world (docs/worlds.md). ``realism(...)`` measures a dataset against them;
``lit-switch data stats --json`` prints the block for every dataset it can.

- ``table6_inside``: per subtask, the share of play demos whose contact onset and release both
  lie inside the Table 6 window as printed (the paper's crops were cut to human timing, so a
  human-like world keeps each contact inside them). Onset and release come from the expert's
  phase log: the onset is ``meta["phases"][s]["contact"]``, the release the step after the last
  closed gripper command (action dim 7) of the subtask's plan (after a regrasp, the final
  opening). A hand still closed where the demo ends has no release inside any window.
- ``removed_share``: the share of play steps that the Table 6 crops leave out (paper: 30%,
  92k of about 130k steps kept).
- ``mean_play_length``: the paper's demos run about 227-229 steps; ``targets_fit`` is the
  share of target demos whose last reward comes before the 280-step episode limit.
- ``route_modes``: per subtask and transit, the shares of its route modes (``data.routes``).
- ``expert_bar``: the expert's success over the attempts the dataset used (its manifest).
"""

from __future__ import annotations

import numpy as np

from lit_switch.data.crop import subtask_local
from lit_switch.data.routes import MIN_SILHOUETTE, route_modes
from lit_switch.data.stats import crop_stats
from lit_switch.data.trajectory import Trajectory
from lit_switch.kitchen.env import EPISODE_STEPS
from lit_switch.kitchen.tasks import CROP_WINDOWS

GRIP = 7  # action dim of the gripper command; >= 0 opens the hand
TARGETS = {
    "table6_inside": 0.95,  # worst subtask, at least
    "removed_share": (0.27, 0.33),  # 30 +- 3%
    "mean_play_length": (219.0, 239.0),  # 229 +- 10 steps
    "targets_fit": 1.0,  # every target demo inside the 280-step episode
    "route_modes": (3, 0.15),  # at least 3 modes, each taken by at least 15% of the demos
    "expert_bar": (0.98, 0.95),  # every subtask / every chain, from the perturbed reset, within 280 steps
}
CLUSTERING = (f"k-means (k = 2..6, k-means++ seeding) on tool-point paths resampled by arc length, their "
              f"chord removed; the k of highest mean silhouette if it is >= {MIN_SILHOUETTE}, else one mode")


def contact_span(traj: Trajectory, subtask: str) -> tuple[int, int | None] | None:
    """(onset, release) steps of ``subtask`` in a generated demo, None without a phase log.

    The release is the first step after the plan's last closed-gripper command, None when the hand
    is still closed at the plan's end or where the demo was cut.
    """
    ph = (traj.meta.get("phases") or {}).get(subtask)
    if not ph or "contact" not in ph:
        return None
    onset, stop = int(ph["contact"]), min(int(ph.get("end", len(traj))), len(traj))
    closed = np.flatnonzero(traj.actions[onset:stop, GRIP] < 0)
    if not closed.size:
        return onset, onset  # a close the labels do not show: the release is not after the onset
    release = onset + int(closed[-1]) + 1
    return onset, (release if release < stop else None)


def table6_inside(play: list[Trajectory]) -> dict[str, float]:
    """Per subtask: the share of demos whose onset and release lie inside its Table 6 window."""
    hits: dict[str, list[bool]] = {}
    for tr in play:
        steps = tr.reward_steps()
        for s in tr.tasks:
            span = contact_span(tr, s) if s in steps else None
            if span is None:
                continue
            pre, post = CROP_WINDOWS[s]
            inside = span[1] is not None and steps[s] + pre <= span[0] and span[1] <= steps[s] + post
            hits.setdefault(s, []).append(inside)
    return {s: round(float(np.mean(v)), 4) for s, v in sorted(hits.items())}


def targets_fit(targets: list[Trajectory]) -> float | None:
    """Share of target demos whose every listed subtask is rewarded before step 280."""
    if not targets:
        return None
    ok = [all(tr.reward_steps().get(s, EPISODE_STEPS) < EPISODE_STEPS for s in tr.tasks) for tr in targets]
    return round(float(np.mean(ok)), 4)


def route_met(shares: list[float]) -> bool:
    """True where a route has the modes the criterion asks: at least k, each taken by the least share."""
    k, least = TARGETS["route_modes"]
    return sum(s >= least for s in shares) >= k


def checks(block: dict) -> dict[str, bool | None]:
    """Each criterion met (True), missed (False) or not measurable on this data (None)."""
    t = TARGETS
    inside, modes, bar = block["table6_inside"], block["route_modes"], block["expert_bar"]
    lo, hi = t["removed_share"]
    llo, lhi = t["mean_play_length"]
    return {
        "table6_inside": min(inside.values()) >= t["table6_inside"] if inside else None,
        "removed_share": lo <= block["removed_share"] <= hi,
        "mean_play_length": llo <= block["mean_play_length"] <= lhi,
        "targets_fit": None if block["targets_fit"] is None else block["targets_fit"] >= t["targets_fit"],
        "route_modes": all(route_met(v) for v in modes.values()) if modes else None,
        "expert_bar": (None if not bar else min(bar["subtasks"].values()) >= t["expert_bar"][0]
                       and min(bar["chains"].values()) >= t["expert_bar"][1]),
    }


def realism(play: list[Trajectory], targets: list[Trajectory], bar: dict | None = None) -> dict:
    """The realism block of a dataset: its figures, the targets and which criteria it meets."""
    crops = subtask_local(play, "play", allow_empty=True, windows=dict(CROP_WINDOWS))
    block = {
        "table6_inside": table6_inside(play),
        "removed_share": crop_stats(play, crops)["removed_share"],
        "mean_play_length": round(float(np.mean([len(t) for t in play])), 2) if play else 0.0,
        "targets_fit": targets_fit(targets),
        "route_modes": route_modes(play) if any(t.meta.get("phases") for t in play) else {},
        "expert_bar": bar or None,
        "clustering": CLUSTERING,
        "targets": {k: list(v) if isinstance(v, tuple) else v for k, v in TARGETS.items()},
    }
    block["checks"] = checks(block)
    return block
