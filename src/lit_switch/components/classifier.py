"""The skill-effectiveness classifier f_xi(s, g) (Sec. 2.4.1, Algorithm 5; Table 7).

MLP 2 x 400, ReLU, sigmoid output on cat(s, g), trained with binary cross-entropy on a third
of positives (s_t, s_{t+H'-1}), H' ~ U[5, 15], a third with the state or goal replaced by a
random buffer state and a third replaced by a fake state from sigma(s)
(``data.batches.ClassifierBatch``). The net outputs a logit; ``score`` applies the sigmoid
(numerically the same model, stabler loss).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
import torch.nn.functional as F
from torch import Tensor

from lit_switch.components.base import Component
from lit_switch.nets.mlp import MLP


class Classifier(Component):
    """Args: state_dim; hidden x n_hidden (400 x 2); lr (Adam 5e-4); state_view, state_mean,
    state_std as every component."""

    def __init__(
        self,
        state_dim: int,
        hidden: int = 400,
        n_hidden: int = 2,
        lr: float = 5e-4,
        state_view: str = "positions",
        state_mean: Sequence[float] | None = None,
        state_std: Sequence[float] | None = None,
    ):
        super().__init__(state_dim, state_mean, state_std)
        self.save_hyperparameters(ignore=["state_mean", "state_std"])
        self.net = MLP(2 * state_dim, 1, hidden, n_hidden, "relu")

    def logits(self, state: Tensor, goal: Tensor) -> Tensor:
        """Raw (B, d), (B, d) -> (B,) logits of f(s, g)."""
        return self.net(torch.cat([self.normalize(state), self.normalize(goal)], dim=-1)).squeeze(-1)

    def _shared_step(self, batch: dict[str, Tensor], stage: str) -> tuple[Tensor, dict[str, Tensor]]:
        logits = self.logits(batch["state"], batch["goal"])
        label = batch["label"]
        loss = F.binary_cross_entropy_with_logits(logits, label)
        correct = ((logits > 0).float() == label).float()
        metrics = {"accuracy": correct.mean()}
        kind = batch.get("kind")
        if kind is not None and stage == "val":
            for k, name in ((0, "positive"), (1, "buffer_negative"), (2, "fake_negative")):
                mask = kind == k
                if mask.any():
                    metrics[f"accuracy_{name}"] = correct[mask].mean()
        return loss, metrics

    def score(self, state: Tensor, goal: Tensor) -> Tensor:
        """f(s, g): raw (B, d), (B, d) -> (B,) probability that the skill reaches g from s."""
        return torch.sigmoid(self.logits(state, goal))
