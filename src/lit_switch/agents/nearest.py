"""``nn``: the non-parametric baseline, the demo's own action at the nearest demo state.

At each step a_t = a_demo[i*] with i* = argmin_i ||(s_t - s_demo[i]) / sigma||, sigma the
per-dimension standard deviation of the demo's own states (floored, so dimensions the demo
never moves do not dominate). Closed loop, no training and no offline data: the idea of VINN
(Pari et al., 2021) with k = 1 on raw states. Every learned agent should beat it; where it
does not, the learned part adds nothing over looking the demo up.
"""

from __future__ import annotations

import numpy as np
import torch

from lit_switch.agents.base import Agent, Step

SIGMA_FLOOR = 1e-2  # state units (rad or m): below it a dimension counts as still


class DemoNormalizer:
    """(s - mean) / max(std, floor) with the demo's own statistics (no model involved)."""

    def __init__(self, states: torch.Tensor, floor: float = SIGMA_FLOOR):
        self.mean = states.mean(0)
        self.std = states.std(0, unbiased=False).clamp(min=floor)

    def normalize(self, states: torch.Tensor) -> torch.Tensor:
        return (states - self.mean) / self.std


class NearestNeighborAgent(Agent):
    """a = a_demo[nearest demo index] (the last action for the demo's final state)."""

    def __init__(self, view: str = "positions"):
        super().__init__("nn", view)

    def _reset(self, seeds: list[int]) -> None:
        self.norm = DemoNormalizer(self.demo_states)
        self.keys = self.norm.normalize(self.demo_states)

    def _act(self, states: torch.Tensor) -> Step:
        q = self.norm.normalize(states)
        idx = ((q[:, None, :] - self.keys[None]) ** 2).sum(-1).argmin(dim=1)
        a = self.demo_actions[idx.clamp(max=len(self.demo_actions) - 1)]
        n = len(states)
        return Step(a, ["nn"] * n, np.full(n, np.nan), idx.numpy(), idx.numpy())
