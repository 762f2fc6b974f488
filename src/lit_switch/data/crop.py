"""Subtask-local crops (paper Sec. 4.2 and Table 6), windows fitted to the data, the end of a demo.

A crop of subtask s with reward step t_r and window (pre, post) = ``windows[s]`` holds the
steps [t_r + pre, t_r + post] inclusive, clipped to the demo's [0, T): that is actions
t_r+pre .. t_r+post and one more observation. Crops of neighbouring subtasks may overlap.

Two window tables:
- ``table6``: the paper's (``kitchen.tasks.CROP_WINDOWS``), fitted to human timing; used for
  real D4RL / Minari data, whose demos carry no phase log;
- ``fitted``: derived from the expert's own phase log (``meta["phases"]`` of generated demos,
  ``kitchen.expert.episode.phases_of``) by ``fit_windows``: per subtask, ``pre`` reaches back
  to ``lead`` steps before the contact (the grasp closing, or the push starting) and ``post``
  forward to the end of the release and retreat, in ``coverage`` (99%) of the demos, so every
  crop holds the end of the approach, the grasp or push and the release, and the transit
  between subtasks (homing, via-points, the move to the pre-point) stays out. Table 6 fitted to our expert cuts 95% of the kettle grasps out (the
  grasp closes 17 steps before the reward, the window opens at 15).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from lit_switch.data.trajectory import Trajectory
from lit_switch.errors import UserError
from lit_switch.kitchen.tasks import CROP_WINDOWS, SUBTASKS

WINDOW_MODES = ("fitted", "table6")
Windows = dict[str, tuple[int, int]]


def crop_bounds(t_r: int, subtask: str, length: int, windows: Windows | None = None) -> tuple[int, int]:
    """Half-open step range [start, stop) of the crop of ``subtask`` rewarded at ``t_r``.

    >>> crop_bounds(30, "microwave", 100)   # Table 6 window (-25, 14): steps 5..44
    (5, 45)
    >>> crop_bounds(20, "microwave", 30)    # clipped to the demo
    (0, 30)
    """
    pre, post = (windows or CROP_WINDOWS)[subtask]
    return max(0, t_r + pre), min(length, t_r + post + 1)


def play_end(traj: Trajectory, windows: Windows | None = None) -> int:
    """Steps of a recorded demo worth keeping: through the last reward's post window.

    The human demos end shortly after their last subtask; our expert records a fixed 320
    steps, so the tail after ``t_r(last) + post(last)`` is idle and is cut (docs/data.md).
    Returns ``len(traj)`` when no listed subtask was rewarded.
    """
    steps = traj.reward_steps()
    rewarded = [(steps[s], s) for s in traj.tasks if s in steps]
    if not rewarded:
        return len(traj)
    t_last, s_last = max(rewarded)
    return crop_bounds(t_last, s_last, len(traj), windows)[1]


def phase_offsets(play: list[Trajectory]) -> dict[str, dict[str, list[int]]]:
    """Per subtask, each demo's phase steps relative to its reward step (from ``meta['phases']``).

    -> {subtask: {"approach": [...], "contact": [...], "end": [...]}}; demos without a phase
    log (real data) or a subtask without a reward are skipped.
    """
    out: dict[str, dict[str, list[int]]] = {}
    for tr in play:
        phases = tr.meta.get("phases") or {}
        steps = tr.reward_steps()
        for s, ph in phases.items():
            if s not in steps:
                continue
            rel = out.setdefault(s, {"approach": [], "contact": [], "end": []})
            for key in rel:
                if key in ph:
                    rel[key].append(int(ph[key]) - steps[s])
    return out


def fit_windows(play: list[Trajectory], coverage: float = 0.99, lead: int = 8) -> tuple[Windows, dict[str, int]]:
    """Crop windows from the expert's phase log; (windows, demos per subtask it was fitted on).

    pre = -ceil(the ``coverage`` quantile of t_r - t_contact) - ``lead`` (steps of the final
    approach before the contact), post = ceil(the ``coverage`` quantile of t_end - 1 - t_r),
    each at least as wide as reaching the reward step itself (pre <= 0 <= post). A subtask no
    demo logged keeps its Table 6 window. On the default data, lead 8 removes 27% of the play
    steps (the paper's crops: 30%); the approach start itself would keep 87%, transits included.
    """
    if not 0.5 <= coverage <= 1.0:
        raise UserError(f"data.crop.coverage={coverage}: use a share in [0.5, 1] (0.99: 99% of the demos)")
    if lead < 0:
        raise UserError(f"data.crop.lead={lead}: give the steps of approach kept before the contact (>= 0)")
    offsets = phase_offsets(play)
    windows: Windows = dict(CROP_WINDOWS)
    counts: dict[str, int] = {}
    for s in SUBTASKS:
        rel = offsets.get(s)
        if not rel or not rel["contact"] or not rel["end"]:
            continue
        pre = -math.ceil(float(np.quantile(-np.asarray(rel["contact"]), coverage))) - int(lead)
        post = math.ceil(float(np.quantile(np.asarray(rel["end"]) - 1, coverage)))
        windows[s] = (min(pre, 0), max(post, 0))
        counts[s] = len(rel["contact"])
    return windows, counts


def crops_of(traj: Trajectory, parent: int, windows: Windows | None = None) -> list[Trajectory]:
    """The subtask-local crops of one demo, one per rewarded subtask, in reward order.

    Subtasks rewarded but not listed in ``traj.tasks`` (real data: ``tasks`` are the ones
    completed) are cropped too only if listed; a crop's ``tasks`` is its one subtask.
    """
    steps = traj.reward_steps()
    out = []
    for t_r, s in sorted((steps[s], s) for s in traj.tasks if s in steps):
        start, stop = crop_bounds(t_r, s, len(traj), windows)
        if stop - start < 1:
            continue
        piece = traj.slice(start, stop, parent=parent, offset=start, subtask=s, reward_step=t_r - start)
        out.append(replace(piece, tasks=(s,), meta={k: v for k, v in piece.meta.items() if k != "phases"}))
    return out


def subtask_local(play: list[Trajectory], source: str = "the dataset", allow_empty: bool = False,
                  windows: Windows | None = None) -> list[Trajectory]:
    """All crops of all demos (``windows``: None = Table 6); an empty result is a UserError
    (nothing to learn skills from) unless ``allow_empty`` (``data stats`` describes random play
    as it is: 0 crops)."""
    out = [c for i, tr in enumerate(play) for c in crops_of(tr, i, windows)]
    if not out and not allow_empty:
        raise UserError(f"subtask_local of {source} is empty: no demo completes a subtask (no object reaches "
                        "its goal within 0.3, e.g. random play), so there is nothing to pretrain on; use a "
                        "dataset whose demos complete subtasks (D4RL kitchen-complete/partial/mixed or "
                        "`lit-switch data generate`; `lit-switch data stats FILE` shows the counts)")
    return out


def coverage_report(play: list[Trajectory], windows: Windows | None = None) -> dict[str, dict]:
    """Per subtask: its window, and the share of demos whose contact onset and approach start lie
    inside the crop (what ``data stats`` prints; demos without a phase log are not counted)."""
    windows = windows or CROP_WINDOWS
    out: dict[str, dict] = {}
    for s, rel in phase_offsets(play).items():
        pre, _post = windows[s]
        c, a = np.asarray(rel["contact"]), np.asarray(rel["approach"])
        out[s] = {"window": [int(pre), int(_post)], "demos": int(len(a)),
                  "contact_inside": round(float(np.mean(c >= pre)), 4) if len(c) else None,
                  "approach_inside": round(float(np.mean(a >= pre)), 4) if len(a) else None,
                  "contact_median": float(np.median(c)) if len(c) else None}
    return out
