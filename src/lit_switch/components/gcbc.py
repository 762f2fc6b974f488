"""Goal-conditioned behavioural cloning (Sec. 2.3, Algorithm 1; Table 7).

pi_GCBC(a | s, g): MLP 2 x 400, ReLU, tanh output, on cat(s, g) with hindsight-relabelled
goals g = s_{t+H'-1}, H' ~ U[5, 20] (``data.batches.GoalBatch``). Maximising log pi under a
fixed-variance Gaussian is minimising the squared error, so the loss is the MSE to a_t.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
import torch.nn.functional as F
from torch import Tensor

from lit_switch.components.base import Component
from lit_switch.nets.mlp import MLP


class GCBC(Component):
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
        self.policy = MLP(2 * state_dim, action_dim, hidden, n_hidden, "relu", out_activation="tanh")

    def _shared_step(self, batch: dict[str, Tensor], stage: str) -> tuple[Tensor, dict[str, Tensor]]:
        x = torch.cat([self.normalize(batch["state"]), self.normalize(batch["goal"])], dim=-1)
        loss = F.mse_loss(self.policy(x), batch["action"])
        return loss, {}

    def act(self, state: Tensor, goal: Tensor) -> Tensor:
        """Raw state (B, d), raw goal (B, d) -> action (B, a) in [-1, 1]."""
        return self.policy(torch.cat([self.normalize(state), self.normalize(goal)], dim=-1))
