"""What the five LightningModules share: normaliser buffers and the _shared_step pattern.

The normalisation statistics are registered buffers, not hyperparameters: they travel in the
state_dict, in a checkpoint and in a pickled module (what the registry stores), and
``load_from_checkpoint`` rebuilds them from the state_dict (the constructor then gets None).
"""

from __future__ import annotations

import copy
from collections.abc import Sequence

import lightning as L
import numpy as np
import torch
from torch import Tensor

from lit_switch.components.chunking import advance_log_step, run_chunk
from lit_switch.data.normalization import Normalizer


def _vector(x: Sequence[float] | np.ndarray | None, dim: int, fill: float) -> Tensor:
    if x is None:
        return torch.full((dim,), fill)
    t = torch.as_tensor(np.asarray(x, dtype=np.float32))
    if t.shape != (dim,):
        raise ValueError(f"normaliser vector of shape {tuple(t.shape)} for state_dim {dim}")
    return t


class Component(L.LightningModule):
    """Base of every component: ``normalize`` raw states; train/val steps via ``_shared_step``.

    Subclasses call ``super().__init__(state_dim, state_mean, state_std)`` then
    ``self.save_hyperparameters(ignore=["state_mean", "state_std"])`` and implement
    ``_shared_step(batch, stage) -> (loss, metrics)``; metrics are logged as
    ``{stage}/{name}`` (``train/loss``, ``val/loss``, ...). Optimisation is manual, in chunks of
    batches (``components.chunking``); gradient clipping is the trainer's ``GradClip`` callback.
    """

    # Table 7: Adam for GCBC / BC / classifier / distance; the skill VAE too by default
    # (skill_vae.optimizer; FIST's RAdam diverged there: docs/components.md).
    optimizer: type[torch.optim.Optimizer] = torch.optim.Adam

    def __init__(self, state_dim: int, state_mean: Sequence[float] | None, state_std: Sequence[float] | None):
        super().__init__()
        self.register_buffer("state_mean", _vector(state_mean, state_dim, 0.0))
        self.register_buffer("state_std", _vector(state_std, state_dim, 1.0))

    @staticmethod
    def normalizer_kwargs(normalizer: Normalizer) -> dict:
        return {"state_mean": normalizer.mean.tolist(), "state_std": normalizer.std.tolist()}

    @property
    def normalizer(self) -> Normalizer:
        return Normalizer(self.state_mean.cpu().numpy(), self.state_std.cpu().numpy())

    def normalize(self, states: Tensor) -> Tensor:
        """(..., d) raw -> (..., d) normalised with the training statistics (float32, like the buffers)."""
        return (states.to(self.state_mean.dtype) - self.state_mean) / self.state_std

    def _shared_step(self, batch: dict[str, Tensor], stage: str) -> tuple[Tensor, dict[str, Tensor]]:
        raise NotImplementedError

    def configure_optimizers(self) -> torch.optim.Optimizer:
        return self.optimizer(self.parameters(), lr=self.hparams.lr)

    def _log_metrics(self, metrics: dict[str, Tensor], stage: str, batch_size: int) -> None:
        self.log_dict(
            {f"{stage}/{k}": v.detach() for k, v in metrics.items()},
            prog_bar=False,
            on_step=stage == "train",
            on_epoch=stage != "train",
            batch_size=batch_size,
        )

    @property
    def automatic_optimization(self) -> bool:
        """Always False: ``training_step`` runs its own optimiser steps, one per batch of a chunk
        (``components.chunking``). A property, so a module pickled before chunking trains the same way."""
        return False

    def training_step(self, chunk: dict[str, Tensor] | list[dict[str, Tensor]], batch_idx: int) -> Tensor | None:
        """One optimiser step per batch of ``chunk`` (a batch, or a list of ``steps_per_call`` batches)."""
        batches = [chunk] if isinstance(chunk, dict) else chunk
        done, loss, metrics, batch = run_chunk(self, batches)
        if not done:
            return None
        advance_log_step(self, done)
        # train/* reach the logger only every trainer.log_every_n_steps (a chunk end); logging them
        # on the other steps is pure per-step overhead (about 1 ms of Lightning bookkeeping).
        if self.trainer._logger_connector.should_update_logs:
            self._log_metrics({"loss": loss, **metrics}, "train", len(next(iter(batch.values()))))
        return loss

    def validation_step(self, batch: dict[str, Tensor], batch_idx: int) -> Tensor:
        loss, metrics = self._shared_step(batch, "val")
        self._log_metrics({"loss": loss, **metrics}, "val", len(next(iter(batch.values()))))
        return loss

    def export(self) -> Component:
        """A detached, eval-mode copy on CPU with no trainer attached (what the registry stores)."""
        out = copy.deepcopy(self).cpu().eval()  # LightningModule.__getstate__ drops the trainer
        for p in out.parameters():
            p.requires_grad_(False)
        return out
