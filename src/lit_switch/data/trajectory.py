"""The trajectory record every reader returns and every learner consumes.

One ``Trajectory`` is one episode (a long-horizon demo or a subtask-local crop):
T actions and T + 1 observations. The observation is stored in the 59-d FrankaKitchen-v1
layout (robot qpos 0:9, robot qvel 9:18, object qpos 18:39, object qvel 39:59); sources
without velocities (D4RL) hold zeros there and ``has_velocities=False``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from lit_switch.errors import UserError
from lit_switch.kitchen.env import OBJECT_QPOS, OBS_DIM, ROBOT_QPOS
from lit_switch.kitchen.tasks import SUBTASKS

STATE_VIEWS = ("positions", "full")
PAUSE_TOL = 0.02  # rad per step: an arm with every joint moving less than this stands still


@dataclass
class Trajectory:
    observations: np.ndarray          # (T+1, 59) float32, FrankaKitchen-v1 layout
    actions: np.ndarray               # (T, 9) float32 in [-1, 1]
    rewards: np.ndarray               # (T,) float32: tasks completed at that step
    completions: np.ndarray           # (T, 7) bool: subtask j (SUBTASKS order) completed AT step t
    object_state: np.ndarray | None   # (T+1, 21) noise-free object qpos, None where unknown
    tasks: tuple[str, ...]            # the subtasks the episode was asked to do, in order
    has_velocities: bool = True
    meta: dict = field(default_factory=dict)  # e.g. seed, source, parent demo and crop offset, expert phases
    sim_state: np.ndarray | None = None  # (T+1, k) float64 MuJoCo state per observation (kitchen.starts), where recorded

    def __post_init__(self):
        T = len(self.actions)
        if self.observations.shape != (T + 1, OBS_DIM):
            raise UserError(f"trajectory has observations {self.observations.shape} for {T} actions: expected ({T + 1}, {OBS_DIM})")
        if self.completions.shape != (T, len(SUBTASKS)):
            raise UserError(f"trajectory completions {self.completions.shape}: expected ({T}, {len(SUBTASKS)})")
        if self.sim_state is not None and len(self.sim_state) != T + 1:
            raise UserError(f"trajectory sim_state has {len(self.sim_state)} rows for {T} actions: expected {T + 1}")

    def __len__(self) -> int:
        return len(self.actions)

    def reward_steps(self) -> dict[str, int]:
        """First step t whose completions hold each subtask (the reward step t_r)."""
        out = {}
        for j, name in enumerate(SUBTASKS):
            hit = np.flatnonzero(self.completions[:, j])
            if hit.size:
                out[name] = int(hit[0])
        return out

    def slice(self, start: int, stop: int, **meta) -> Trajectory:
        """Steps [start, stop): actions start..stop-1, observations start..stop."""
        return Trajectory(
            observations=self.observations[start : stop + 1],
            actions=self.actions[start:stop],
            rewards=self.rewards[start:stop],
            completions=self.completions[start:stop],
            object_state=None if self.object_state is None else self.object_state[start : stop + 1],
            tasks=self.tasks,
            has_velocities=self.has_velocities,
            meta={**self.meta, **meta},
            sim_state=None if self.sim_state is None else self.sim_state[start : stop + 1],
        )


def state_view(observations: np.ndarray, view: str = "positions", *, has_velocities: bool = True) -> np.ndarray:
    """The state a learner sees. positions: (.., 30) robot + object qpos; full: (.., 59)."""
    if view == "positions":
        return np.concatenate([observations[..., ROBOT_QPOS], observations[..., OBJECT_QPOS]], axis=-1)
    if view == "full":
        if not has_velocities:
            raise UserError("state_view=full needs velocities, which this data has none of (D4RL): use data.state_view=positions")
        return observations
    raise UserError(f"unknown state view {view!r}: use one of {', '.join(STATE_VIEWS)}")


def start_pause(traj: Trajectory, tol: float = PAUSE_TOL) -> int:
    """Leading steps in which the arm stands still (every arm joint moves less than ``tol`` rad to
    the next state): the expert's reaction-time pause at the reset (``START_PAUSE``), or a
    human's. 0 where the arm moves at once, or never."""
    q = traj.observations[:, ROBOT_QPOS][:, :7]
    moving = np.flatnonzero(np.abs(np.diff(q, axis=0)).max(axis=1) >= tol)
    return int(moving[0]) if moving.size else 0


def without_start_pause(traj: Trajectory, tol: float = PAUSE_TOL) -> Trajectory:
    """``traj`` from the first step its arm moves (``meta['start_pause']``: the steps left out)."""
    k = start_pause(traj, tol)
    return traj.slice(k, len(traj), start_pause=k) if k else traj
