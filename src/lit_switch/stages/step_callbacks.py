"""Callbacks that keep two Trainer features working in optimiser steps under chunked manual optimisation.

- ``GradClip``: Lightning's ``Trainer(gradient_clip_val=...)`` refuses manual optimisation; this
  is the same clipping call at the same point of every optimiser step.
- ``StepProgressBar``: Lightning's bar counts training batches, which are now chunks of
  ``steps_per_call`` optimiser steps; this one counts the steps.
- ``Snapshots``: the weights-only form of the module every N optimiser steps, for learning
  curves measured in closed loop (``scripts/learning_curve.py`` probes each snapshot).
"""

from __future__ import annotations

from pathlib import Path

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


class StepLines(Callback):
    """The fit's progress as lines, for a stream that is not a terminal (``terminal.LineBar``): one
    line each tenth of ``max_steps`` (at least 30 s apart) and one at the end, instead of tqdm's
    carriage-return redraws, so a fit written to a file reads as it does on a terminal."""

    def __init__(self, name: str) -> None:
        self.name, self.bar = name, None

    def on_train_start(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        from lit_switch.terminal import LineBar

        self.bar = LineBar(max(int(trainer.max_steps), 1), f"fit {self.name}", "steps")
        self.bar.n = float(trainer.global_step)

    def on_train_batch_end(self, trainer: L.Trainer, pl_module: L.LightningModule, outputs, batch, batch_idx: int) -> None:
        if self.bar is not None:
            loss = trainer.callback_metrics.get("train/loss")
            self.bar.set_postfix_str("" if loss is None else f"train/loss {float(loss):.4g}")
            self.bar.update(trainer.global_step - self.bar.n)

    def on_train_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if self.bar is not None:
            self.bar.close()


class Snapshots(Callback):
    """Writes ``<folder>/step-<N>/weights.pt`` (the weights-only form, ``registry/weights.py``)
    each time the fit passes a multiple of ``every`` optimiser steps, and at its end.

    Each folder loads like one from ``lit-switch models pull`` (``evaluate.models.<role>=DIR``).
    With chunks of ``steps_per_call`` steps the snapshot is taken at the first chunk end at or
    past the multiple, named by the step it was taken at.
    """

    def __init__(self, every: int, folder: str | Path) -> None:
        self.every, self.folder = int(every), Path(folder)
        self.next = self.every

    def _save(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        from lit_switch.registry.weights import WEIGHTS_FILE, save_weights

        if not trainer.is_global_zero:
            return
        out = self.folder / f"step-{trainer.global_step}"
        out.mkdir(parents=True, exist_ok=True)
        was = pl_module.training
        save_weights(pl_module.eval(), out / WEIGHTS_FILE)
        pl_module.train(was)

    def on_train_batch_end(self, trainer: L.Trainer, pl_module: L.LightningModule, outputs, batch, batch_idx: int) -> None:
        if self.every > 0 and trainer.global_step >= self.next:
            self._save(trainer, pl_module)
            self.next = (trainer.global_step // self.every + 1) * self.every

    def on_fit_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if self.every > 0 and not trainer.interrupted and not (self.folder / f"step-{trainer.global_step}").exists():
            self._save(trainer, pl_module)
