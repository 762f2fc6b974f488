"""Subgoal retrieval (paper Sec. 2.2, Algorithm 4): nearest demo state, then H steps ahead.

g = s_demo[min(i* + H, T)] with i* = argmin_i d(s_t, s_demo[i]) over the whole demo; d is the
learned distance ||h(s) - h(s')||^2 (App. A.2) or the Euclidean distance between states
normalised with a model's training statistics (``metric='euclidean'``).

``window`` W (not the paper's) restricts i* to [i_prev, i_prev + W], i_prev the episode's last
index: progress along the demo cannot jump back, nor forward past W steps. A retriever lives for
one block of episodes (the agents build one per reset), so i_prev starts at 0 in each episode.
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
        window: None (the whole demo, the paper's) or W >= 1: a forward window from the last index.
    """

    def __init__(self, demo_states: Tensor, horizon: int, metric: str, distance=None, normalizer=None,
                 window: int | None = None):
        if metric not in METRICS:
            raise UserError(f"retrieval.metric={metric!r}: use one of {', '.join(METRICS)}")
        if horizon < 0:
            raise UserError(f"retrieval.horizon={horizon} must be >= 0")
        if metric == "learned" and distance is None:
            raise UserError("retrieval.metric=learned needs a distance model: register one (lit-switch pretrain) or use retrieval.metric=euclidean")
        self.embed = distance.embed if metric == "learned" else normalizer.normalize
        if window is not None and int(window) < 1:
            raise UserError(f"retrieval.window={window} must be >= 1 (steps ahead of the last index), or null for the whole demo")
        self.horizon = int(horizon)
        self.window = None if window is None else int(window)
        self.last = len(demo_states) - 1
        self.keys = self.embed(demo_states)  # (T+1, e)
        self.prev: Tensor | None = None  # (N,) the last index of each episode (window only)

    @torch.no_grad()
    def nearest(self, states: Tensor) -> Tensor:
        """(N, d) raw -> (N,) index of the nearest demo state (first one on ties)."""
        q = self.embed(states)
        d2 = ((q[:, None, :] - self.keys[None]) ** 2).sum(-1)  # (N, T+1), exact (no cdist shortcut)
        if self.window is None:
            return d2.argmin(dim=1)
        if self.prev is None or len(self.prev) != len(states):
            self.prev = torch.zeros(len(states), dtype=torch.long)
        i = torch.arange(d2.shape[1])[None]
        lo, hi = self.prev[:, None], self.prev[:, None] + self.window
        d2 = d2.masked_fill((i < lo) | (i > hi), float("inf"))
        self.prev = d2.argmin(dim=1)
        return self.prev.clone()

    def lookup(self, states: Tensor) -> tuple[Tensor, Tensor]:
        """(N, d) -> (nearest index (N,), subgoal index (N,) = min(index + H, T))."""
        idx = self.nearest(states)
        return idx, (idx + self.horizon).clamp(max=self.last)
