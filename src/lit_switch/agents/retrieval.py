"""Subgoal retrieval (paper Sec. 2.2, Algorithm 4): nearest demo state, then H steps ahead.

g = s_demo[min(i* + H, T)] with i* = argmin_i d(s_t, s_demo[i]) over the whole demo; d is the
learned distance ||h(s) - h(s')||^2 (App. A.2) or the Euclidean distance between states
normalised with a model's training statistics (``metric='euclidean'``).
"""

from __future__ import annotations

import torch
from torch import Tensor

from lit_switch.errors import UserError

METRICS = ("learned", "euclidean")


class GoalRetriever:
    """Look-up of the nearest demo state and its H-step look-ahead.

    Args:
        demo_states: (T+1, d) raw demo states.
        horizon: H, the look-ahead (Table 7: 10).
        metric: 'learned' (needs ``distance``, a Distance component) or 'euclidean'
            (needs ``normalizer``, any component with ``normalize``).
    """

    def __init__(self, demo_states: Tensor, horizon: int, metric: str, distance=None, normalizer=None):
        if metric not in METRICS:
            raise UserError(f"retrieval.metric={metric!r}: use one of {', '.join(METRICS)}")
        if horizon < 0:
            raise UserError(f"retrieval.horizon={horizon} must be >= 0")
        if metric == "learned" and distance is None:
            raise UserError("retrieval.metric=learned needs a distance model: register one (lit-switch pretrain) or use retrieval.metric=euclidean")
        self.embed = distance.embed if metric == "learned" else normalizer.normalize
        self.horizon = int(horizon)
        self.last = len(demo_states) - 1
        self.keys = self.embed(demo_states)  # (T+1, e)

    @torch.no_grad()
    def nearest(self, states: Tensor) -> Tensor:
        """(N, d) raw -> (N,) index of the nearest demo state (first one on ties)."""
        q = self.embed(states)
        d2 = ((q[:, None, :] - self.keys[None]) ** 2).sum(-1)  # (N, T+1), exact (no cdist shortcut)
        return d2.argmin(dim=1)

    def lookup(self, states: Tensor) -> tuple[Tensor, Tensor]:
        """(N, d) -> (nearest index (N,), subgoal index (N,) = min(index + H, T))."""
        idx = self.nearest(states)
        return idx, (idx + self.horizon).clamp(max=self.last)
