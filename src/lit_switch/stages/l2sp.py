"""L2-SP: fine-tuning held near the pretrained weights (Li, Grandvalet and Davoine, "Explicit
inductive bias for transfer learning with convolutional networks", ICML 2018).

The penalty (alpha / 2) ||theta - theta_0||^2, theta_0 the weights the fit starts from, is added
as its gradient alpha (theta - theta_0) before every optimiser step, so the loss that Lightning
logs stays the task loss. Not the paper's: ``finetune.<comp>.l2sp`` (null: off).
"""

from __future__ import annotations

import lightning as L
import torch
from lightning.pytorch.callbacks import Callback


class L2SP(Callback):
    """Adds alpha (theta - theta_0) to every parameter's gradient; theta_0 taken at fit start.

    Give it before ``GradClip`` (``build_trainer`` puts the callers' callbacks first): the clip
    then bounds the penalised gradient, as it would a penalty in the loss.
    """

    def __init__(self, alpha: float) -> None:
        self.alpha = float(alpha)
        self.start: list[torch.Tensor] = []

    def on_fit_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        self.start = [p.detach().clone() for p in pl_module.parameters()]

    def on_before_optimizer_step(self, trainer: L.Trainer, pl_module: L.LightningModule, optimizer) -> None:
        with torch.no_grad():
            for p, p0 in zip(pl_module.parameters(), self.start, strict=True):
                if p.grad is not None:
                    p.grad.add_(p - p0, alpha=self.alpha)
