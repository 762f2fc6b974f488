"""Subtask-local crops (paper Sec. 4.2 and Table 6) and the end of a play demo.

A crop of subtask s with reward step t_r and window (pre, post) = ``CROP_WINDOWS[s]`` holds the
steps [t_r + pre, t_r + post] inclusive, clipped to the demo's [0, T): that is actions
t_r+pre .. t_r+post and one more observation. Crops of neighbouring subtasks may overlap.
"""

from __future__ import annotations

from dataclasses import replace

from lit_switch.data.trajectory import Trajectory
from lit_switch.errors import UserError
from lit_switch.kitchen.tasks import CROP_WINDOWS


def crop_bounds(t_r: int, subtask: str, length: int) -> tuple[int, int]:
    """Half-open step range [start, stop) of the crop of ``subtask`` rewarded at ``t_r``.

    >>> crop_bounds(30, "microwave", 100)   # window (-25, 14): steps 5..44
    (5, 45)
    >>> crop_bounds(20, "microwave", 30)    # clipped to the demo
    (0, 30)
    """
    pre, post = CROP_WINDOWS[subtask]
    return max(0, t_r + pre), min(length, t_r + post + 1)


def play_end(traj: Trajectory) -> int:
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
    return crop_bounds(t_last, s_last, len(traj))[1]


def crops_of(traj: Trajectory, parent: int) -> list[Trajectory]:
    """The subtask-local crops of one demo, one per rewarded subtask, in reward order.

    Subtasks rewarded but not listed in ``traj.tasks`` (real data: ``tasks`` are the ones
    completed) are cropped too only if listed; a crop's ``tasks`` is its one subtask.
    """
    steps = traj.reward_steps()
    out = []
    for t_r, s in sorted((steps[s], s) for s in traj.tasks if s in steps):
        start, stop = crop_bounds(t_r, s, len(traj))
        if stop - start < 1:
            continue
        piece = traj.slice(start, stop, parent=parent, offset=start, subtask=s, reward_step=t_r - start)
        out.append(replace(piece, tasks=(s,)))
    return out


def subtask_local(play: list[Trajectory], source: str = "the dataset", allow_empty: bool = False) -> list[Trajectory]:
    """All crops of all demos; an empty result is a UserError (nothing to learn skills from)
    unless ``allow_empty`` (``data stats`` describes random play as it is: 0 crops)."""
    out = [c for i, tr in enumerate(play) for c in crops_of(tr, i)]
    if not out and not allow_empty:
        raise UserError(f"subtask_local of {source} is empty: no demo completes a subtask (no object reaches "
                        "its goal within 0.3, e.g. random play), so there is nothing to pretrain on; use a "
                        "dataset whose demos complete subtasks (D4RL kitchen-complete/partial/mixed or "
                        "`lit-switch data generate`; `lit-switch data stats FILE` shows the counts)")
    return out
