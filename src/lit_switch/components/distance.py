"""The contrastive distance for subgoal look-up (App. A.2, eq. 3).

InfoNCE with a bilinear critic (FIST): for anchors s_t and positives s_{t+k} (1 <= k <= H,
same episode, ``data.batches.DistanceBatch``) the logits z_a W z_p^T (B, B) are trained
with cross-entropy against the diagonal; the other positives of the batch are the
negatives. Inference uses only h: d(s, s') = ||h(s) - h(s')||^2.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
import torch.nn.functional as F
from torch import Tensor

from lit_switch.components.base import Component
from lit_switch.nets.distance import BilinearCritic, StateEncoder


class Distance(Component):
    """State encoder h (d -> 128 -> 128 -> 32, ReLU) + bilinear critic; Adam 1e-3.

    Args:
        state_dim: data width. embed_dim: 32 (Table 7). hidden, n_hidden: 128 x 2 (Table 7).
        horizon: H of the positives (informational; the datamodule samples them).
        lr: Adam learning rate. state_view, state_mean, state_std: as every component.
    """

    def __init__(
        self,
        state_dim: int,
        embed_dim: int = 32,
        hidden: int = 128,
        n_hidden: int = 2,
        horizon: int = 10,
        lr: float = 1e-3,
        state_view: str = "positions",
        state_mean: Sequence[float] | None = None,
        state_std: Sequence[float] | None = None,
    ):
        super().__init__(state_dim, state_mean, state_std)
        self.save_hyperparameters(ignore=["state_mean", "state_std"])
        self.encoder = StateEncoder(state_dim, embed_dim, hidden, n_hidden)
        self.critic = BilinearCritic(embed_dim)

    def _shared_step(self, batch: dict[str, Tensor], stage: str) -> tuple[Tensor, dict[str, Tensor]]:
        za = self.encoder(self.normalize(batch["anchor"]))
        zp = self.encoder(self.normalize(batch["positive"]))
        logits = self.critic(za, zp)                                   # (B, B)
        target = torch.arange(len(za), device=za.device)
        loss = F.cross_entropy(logits, target)
        accuracy = (logits.argmax(-1) == target).float().mean()
        return loss, {"accuracy": accuracy}

    def embed(self, states: Tensor) -> Tensor:
        """h(s): raw states (..., d) -> (..., embed_dim)."""
        return self.encoder(self.normalize(states))

    def distance(self, s: Tensor, s2: Tensor) -> Tensor:
        """d(s, s') = ||h(s) - h(s')||^2: (..., d), (..., d) broadcastable -> (...)."""
        return ((self.embed(s) - self.embed(s2)) ** 2).sum(-1)
