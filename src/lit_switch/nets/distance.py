"""The contrastive distance's nets (App. A.2; encoder sizes from Table 7, critic from FIST).

h(s): state -> 128 -> 128 -> 32 (ReLU); the bilinear critic scores z_a^T W z_p for InfoNCE.
Only h is used at inference: d(s, s') = ||h(s) - h(s')||^2 (eq. 3).
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from lit_switch.nets.mlp import MLP


class StateEncoder(nn.Module):
    """h(s): (..., d) -> (..., embed_dim); `n_hidden` ReLU layers of `hidden` units."""

    def __init__(self, state_dim: int, embed_dim: int, hidden: int, n_hidden: int):
        super().__init__()
        self.mlp = MLP(state_dim, embed_dim, hidden, n_hidden, "relu")

    def forward(self, states: Tensor) -> Tensor:
        return self.mlp(states)


class BilinearCritic(nn.Module):
    """logits[i, j] = z_a[i]^T W z_p[j]: (B, e), (B, e) -> (B, B). W starts at the identity."""

    def __init__(self, embed_dim: int):
        super().__init__()
        self.W = nn.Parameter(torch.eye(embed_dim))

    def forward(self, z_anchor: Tensor, z_positive: Tensor) -> Tensor:
        return z_anchor @ self.W @ z_positive.T
