"""The behavioural-cloning baseline (Sec. 4 'BC'): GCBC's net without the goal.

pi_BC(a | s): MLP 2 x 400, ReLU, tanh output, MSE to a_t on (s_t, a_t) pairs
(``data.batches.BCBatch``); Adam 5e-4, batch 256, as GCBC (the paper gives no separate values).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch.nn.functional as F
from torch import Tensor

from lit_switch.components.base import Component
from lit_switch.nets.mlp import MLP


class BC(Component):
    """Args: state_dim, action_dim; hidden x n_hidden (400 x 2); lr (Adam 5e-4); state_view,
    state_mean, state_std as every component."""

    def __init__(
        self,
        state_dim: int,
        action_dim: int = 9,
        hidden: int = 400,
        n_hidden: int = 2,
        lr: float = 5e-4,
        state_view: str = "positions",
        state_mean: Sequence[float] | None = None,
        state_std: Sequence[float] | None = None,
    ):
        super().__init__(state_dim, state_mean, state_std)
        self.save_hyperparameters(ignore=["state_mean", "state_std"])
        self.policy = MLP(state_dim, action_dim, hidden, n_hidden, "relu", out_activation="tanh")

    def _shared_step(self, batch: dict[str, Tensor], stage: str) -> tuple[Tensor, dict[str, Tensor]]:
        loss = F.mse_loss(self.policy(self.normalize(batch["state"])), batch["action"])
        return loss, {}

    def act(self, state: Tensor) -> Tensor:
        """Raw state (B, d) -> action (B, a) in [-1, 1]."""
        return self.policy(self.normalize(state))
