"""Callbacks that keep two Trainer features working in optimiser steps under chunked manual optimisation.

- ``GradClip``: Lightning's ``Trainer(gradient_clip_val=...)`` refuses manual optimisation; this
  is the same clipping call at the same point of every optimiser step.
- ``StepProgressBar``: Lightning's bar counts training batches, which are now chunks of
  ``steps_per_call`` optimiser steps; this one counts the steps.
"""

from __future__ import annotations

import lightning as L
from lightning.pytorch.callbacks import Callback, TQDMProgressBar


class GradClip(Callback):
    """Clips the total gradient norm over the optimiser's parameters to ``max_norm`` before every step.

    The call Lightning's automatic clipping makes (``LightningModule.clip_gradients(..., "norm")``,
    i.e. ``torch.nn.utils.clip_grad_norm_``), from ``on_before_optimizer_step``: after backward
    and after AMP's unscale, right before ``optimizer.step`` (give it last among the callbacks:
    the ones before it see unclipped gradients, as with Lightning's clipping).
    """

    def __init__(self, max_norm: float) -> None:
        self.max_norm = float(max_norm)

    def on_before_optimizer_step(self, trainer: L.Trainer, pl_module: L.LightningModule, optimizer) -> None:
        pl_module.clip_gradients(optimizer, gradient_clip_val=self.max_norm, gradient_clip_algorithm="norm")


class StepProgressBar(TQDMProgressBar):
    """Lightning's TQDM bar in optimiser steps: total = the epoch's steps (capped at max_steps), n = steps done.

    Epochs are ``num_training_batches`` chunks of ``trainer.datamodule.steps_per_call`` steps (1
    for any other datamodule), all of the same size (``chunking.steps_per_call`` divides
    ``batches_per_epoch``).
    """

    def _epoch_steps(self) -> int | float:
        k = int(getattr(self.trainer.datamodule, "steps_per_call", 1))
        return self.trainer.num_training_batches * k

    def _steps_before_epoch(self) -> int:
        per = self._epoch_steps()
        return int(self.trainer.current_epoch * per) if per != float("inf") else 0

    @property
    def total_train_batches(self) -> int | float:
        t = self.trainer
        total = self._epoch_steps()
        if t.max_epochs == -1 and t.max_steps is not None and t.max_steps > 0:
            total = min(total, t.max_steps - self._steps_before_epoch())
        return total

    def on_train_batch_end(self, trainer: L.Trainer, pl_module: L.LightningModule, outputs, batch, batch_idx: int) -> None:
        # the parent shows batch_idx + 1: pass the steps done in this epoch, minus one
        super().on_train_batch_end(trainer, pl_module, outputs, batch, trainer.global_step - self._steps_before_epoch() - 1)
