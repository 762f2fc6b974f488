"""The batch each component trains on: dicts of tensors, raw (unnormalised) states.

Components normalise inside (their buffers hold the statistics), so the same raw states that
an agent reads from the environment go through the same code path as training batches.
"""

from __future__ import annotations

from typing import TypedDict

from torch import Tensor


class SkillBatch(TypedDict):
    states: Tensor    # (B, H + 1, d): s_t..s_{t+H}
    actions: Tensor   # (B, H, a): a_t..a_{t+H-1}


class DistanceBatch(TypedDict):
    anchor: Tensor    # (B, d): s_t
    positive: Tensor  # (B, d): s_{t+k}, 1 <= k <= H, same episode


class GoalBatch(TypedDict):
    state: Tensor     # (B, d): s_t
    goal: Tensor      # (B, d): s_{t+H'-1}
    action: Tensor    # (B, a): a_t


class BCBatch(TypedDict):
    state: Tensor     # (B, d)
    action: Tensor    # (B, a)


class ClassifierBatch(TypedDict):
    state: Tensor     # (B, d)
    goal: Tensor      # (B, d)
    label: Tensor     # (B,) float: 1 = (s, g) from one sub-trajectory
    kind: Tensor      # (B,) long: 0 positive, 1 buffer negative, 2 fake negative
