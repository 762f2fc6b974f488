"""Read a D4RL kitchen hdf5 (kitchen-complete / partial / mixed-v0) into ``Trajectory`` demos.

Layout (shared notes, data-formats.md): flat arrays ``observations`` (N, 60) = [0:9] robot
qpos, [9:30] object qpos, [30:60] a constant goal block; ``actions`` (N, 9); ``rewards``;
``terminals`` (N,) 1 on the last row of each demo (``timeouts`` too, where set).

Mapping to the 59-d FrankaKitchen-v1 layout: robot qpos -> obs[0:9], object qpos -> obs[18:39],
velocities zero and ``has_velocities=False``; the goal block is dropped. A demo of n rows has n
observations and n actions, but a trajectory needs one observation more than actions, so the
last action (whose outcome is not in the file) is dropped: T = n - 1. Per-step completions
are recovered from the object qpos (the env's 0.3 threshold; first step within it), and the
demo's ``tasks`` are the subtasks it completed, in the order completed. ``rewards`` are
re-derived the same way (tasks completed at that step), not the file's running count.
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

from lit_switch.data.finite import require_finite
from lit_switch.data.minari_io import first_completions, open_hdf5
from lit_switch.data.trajectory import Trajectory
from lit_switch.errors import UserError
from lit_switch.kitchen.env import OBJECT_QPOS, OBS_DIM, ROBOT_QPOS
from lit_switch.kitchen.tasks import SUBTASKS, completions_from_object_qpos

D4RL_OBS_DIM = 60
REQUIRED = ("observations", "actions", "terminals")


def is_d4rl(path: Path) -> bool:
    """True for a flat hdf5 with top-level ``observations`` (not a Minari main_data.hdf5)."""
    try:
        with h5py.File(path, "r") as f:
            return isinstance(f.get("observations"), h5py.Dataset)
    except OSError:
        return False


def demo_bounds(ends: np.ndarray) -> list[tuple[int, int]]:
    """Row ranges [start, stop) of the demos from a (N,) end-marker array.

    >>> demo_bounds(np.array([0, 0, 1, 0, 1, 0]))   # a trailing unmarked segment is a demo too
    [(0, 3), (3, 5), (5, 6)]
    """
    stops = [int(i) + 1 for i in np.flatnonzero(ends)]
    if not stops or stops[-1] != len(ends):
        stops.append(len(ends))
    starts = [0] + stops[:-1]
    return [(a, b) for a, b in zip(starts, stops, strict=True) if b > a]


def to_trajectory(rows: np.ndarray, actions: np.ndarray, source: str, index: int) -> Trajectory:
    """(n, 60 | 59) observation rows + (n, 9) actions -> a Trajectory of n - 1 steps."""
    n = len(rows)
    if rows.shape[1] == D4RL_OBS_DIM:
        obs = np.zeros((n, OBS_DIM), dtype=np.float32)
        obs[:, ROBOT_QPOS] = rows[:, 0:9]
        obs[:, OBJECT_QPOS] = rows[:, 9:30]
        has_vel = False
    else:
        obs = rows.astype(np.float32)
        has_vel = True
    obj = obs[:, OBJECT_QPOS].copy()
    comp = first_completions(completions_from_object_qpos(obj))
    first = {SUBTASKS[j]: int(np.flatnonzero(comp[:, j])[0]) for j in range(len(SUBTASKS)) if comp[:, j].any()}
    return Trajectory(
        observations=obs, actions=actions[: n - 1].astype(np.float32),
        rewards=comp.sum(axis=1).astype(np.float32), completions=comp, object_state=obj,
        tasks=tuple(sorted(first, key=first.get)), has_velocities=has_vel,
        meta={"source": source, "demo": index},
    )


def read_d4rl(path: str | Path) -> list[Trajectory]:
    """Every demo of a D4RL kitchen hdf5 (demos of fewer than 2 rows are skipped)."""
    path = Path(path)
    f = open_hdf5(path, "re-download it")
    with f:
        missing = [k for k in REQUIRED if k not in f]
        if missing:
            raise UserError(f"{path} lacks {', '.join(missing)}: not a D4RL kitchen file (needs "
                            f"{', '.join(REQUIRED)}); check the path or re-download it")
        try:
            obs = f["observations"][()]
            actions = f["actions"][()]
            ends = f["terminals"][()].astype(bool)
            if "timeouts" in f:
                ends |= f["timeouts"][()].astype(bool)
        except (OSError, KeyError) as e:
            raise UserError(f"cannot read {path} ({str(e).splitlines()[0]}): the file is truncated; "
                            "re-download it") from None
    if obs.ndim != 2 or obs.shape[1] not in (D4RL_OBS_DIM, OBS_DIM):
        raise UserError(f"{path} has observations of width {obs.shape[1:]}: expected 60 (D4RL kitchen) "
                        f"or {OBS_DIM} (FrankaKitchen-v1); use a kitchen dataset")
    if not (len(obs) == len(actions) == len(ends)):
        raise UserError(f"{path} has {len(obs)} observations, {len(actions)} actions and {len(ends)} "
                        "terminals: the arrays must have one row each per step; re-download it")
    fix = "re-download it (or drop the demos holding those rows)"
    require_finite(obs, str(path), "observations", fix)
    require_finite(actions, str(path), "actions", fix)
    return [to_trajectory(obs[a:b], actions[a:b], str(path), i)
            for i, (a, b) in enumerate(demo_bounds(ends)) if b - a >= 2]
