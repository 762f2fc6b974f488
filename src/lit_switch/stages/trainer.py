"""The lightning.Trainer, MLflow logger and registering callback of one component's fit.

Everything here is configuration (``configs/trainer.yaml``): accelerator, devices, strategy and
num_nodes scale a fit out (``trainer.strategy=ddp trainer.devices=2``) with no code change.
Checkpoints go to ``<mlruns>/checkpoints/<key>/`` (``default_root_dir`` too, else Lightning
writes into the project's top level). Every fit stops with a UserError at the first
non-finite training loss (``StopOnNonFinite``), so a diverged module is never registered;
``<component>.grad_clip`` clips the gradient norm where a section sets it (``GradClip``). The
components optimise manually in chunks of ``trainer.steps_per_call`` steps per training batch
(``components.chunking``); every count here (max_steps, checkpoint, logging and validation
intervals, the progress bar) is in optimiser steps.
"""

from __future__ import annotations

import math
import sys
import warnings
from collections.abc import Callable
from pathlib import Path

import lightning as L
import torch
from lightning.pytorch.callbacks import Callback, ModelCheckpoint
from lightning.pytorch.loggers import MLFlowLogger
from omegaconf import DictConfig, OmegaConf

from lit_switch.components.chunking import steps_per_call
from lit_switch.errors import UserError
from lit_switch.signals import deferred, release_unwound
from lit_switch.specs.stages import Threads
from lit_switch.stages.step_callbacks import GradClip, Snapshots, StepLines, StepProgressBar

LAST_CKPT = "last.ckpt"
CKPT_ARTIFACT = "last/last.ckpt"  # where MLFlowLogger(log_model="all") logs last.ckpt in the run (<stem>/<name>)

# Two Lightning warnings that chunked manual optimisation makes wrong (components.chunking):
# - at every step checkpoint, that it holds the weights after that step's update: so did the
#   checkpoints of automatic optimisation (saved in on_train_batch_end too), as resume expects;
# - that an epoch has fewer training batches than log_every_n_steps: it compares chunks with steps.
QUIET_WARNINGS = ("Using ModelCheckpoint with manual optimization", "The number of training batches")
for _message in QUIET_WARNINGS:
    warnings.filterwarnings("ignore", message=_message)


class RegisterOnFitEnd(Callback):
    """Calls ``register(module)`` on global rank 0 once a fit has completed.

    ``on_fit_end`` runs only after a fit that finished (max_steps reached or stopped by a
    callback); an exception or Ctrl-C skips it, so a failed fit registers nothing (a signal during
    the registration itself is held back until the version is whole). Logging the
    model with the logger's run id here (not inside ``mlflow.start_run``) keeps the run open
    until Lightning finalises it (measured on MLflow 3.18 with Lightning's MLFlowLogger).
    """

    def __init__(self, register: Callable[[L.LightningModule], int]) -> None:
        self.register = register
        self.version: int | None = None

    def on_fit_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if trainer.is_global_zero and not trainer.interrupted:
            with deferred():  # a Ctrl-C / SIGTERM now lands after the version is whole (tags, alias)
                self.version = self.register(pl_module)


class ReleaseOnInterrupt(Callback):
    """On Ctrl-C / SIGTERM in a fit, frees the store write the signal cut off before Lightning
    marks the logger's run FAILED (``on_exception`` runs first; ``signals.release_unwound``)."""

    def on_exception(self, trainer: L.Trainer, pl_module: L.LightningModule, exception: BaseException) -> None:
        release_unwound(exception)


class StopOnNonFinite(Callback):
    """Raises ``UserError`` naming ``component`` and the step at the first non-finite training loss.

    Checked after every training batch (``outputs["loss"]``, one scalar comparison); a chunk of
    several optimiser steps ends at its first non-finite loss and returns it
    (``chunking.run_chunk``), so the step named is still the first bad one. Under DDP the
    decision is reduced over the ranks (any), so every rank raises together. Lightning
    re-raises it out of ``trainer.fit`` after marking the logger's run FAILED, and
    ``on_fit_end`` never runs, so ``RegisterOnFitEnd`` registers nothing.
    """

    def __init__(self, component: str) -> None:
        self.component = component

    def on_train_batch_end(self, trainer: L.Trainer, pl_module: L.LightningModule, outputs,
                           batch, batch_idx: int) -> None:
        loss = outputs.get("loss") if isinstance(outputs, dict) else outputs
        if loss is None:
            return
        value = float(loss.detach()) if isinstance(loss, torch.Tensor) else float(loss)
        bad = trainer.strategy.reduce_boolean_decision(not math.isfinite(value), all=False)
        if bad:
            step = trainer.global_step - 1  # the step whose loss this is (0-based; global_step has moved on)
            raise UserError(
                f"{self.component}: loss is non-finite ({value}) at step {step}: the fit diverged and "
                f"nothing was registered; set {self.component}.grad_clip (a gradient-norm limit) or lower "
                f"{self.component}.lr and rerun (docs/components.md)")


def set_threads(threads: Threads) -> None:
    """The process's CPU math: ``torch.set_num_threads(trainer.num_threads)`` when positive, and
    float32 denormals flushed to zero when ``trainer.flush_denormal``.

    1 thread is the default: the nets are small (batch 128-1024, 400-unit MLPs), and with 2 intra-op
    threads on a 2-core machine shared with anything else every op waits at OpenMP's barrier
    for a descheduled thread (bench/training_throughput.py: 10x slower; docs/training.md).

    Flushing: a hundred steps into a fit of the distance net, its InfoNCE softmax over the
    (B, B) critic logits holds entries below float32's smallest normal number (1.2e-38; 14% of
    them by step 1000 on the smoke data), and the CPU computes with those in slow microcode: its
    steps got 3-4x slower. As zeros they change nothing that is learned (the weights stayed
    bit-identical over 1000 steps: bench/denormals.py, docs/benchmarks.md). The flag belongs to
    the calling thread and the threads it starts later, so it is set before the thread count.
    """
    torch.set_flush_denormal(threads.flush_denormal)
    n = threads.num_threads
    if n > 0:
        torch.set_num_threads(n)


def make_logger(cfg: DictConfig, tracking_uri: str, run_id: str | None,
                run_name: str, tags: dict[str, str], log_checkpoints: bool = False) -> MLFlowLogger:
    """An MLFlowLogger on ``tracking_uri``; ``run_id`` continues an existing run (resume).

    ``log_checkpoints``: every checkpoint the fit saves is also logged to the run (Lightning's
    ``log_model="all"``: at ``CKPT_ARTIFACT``, replaced at each save), so that another machine
    on the same tracking server can resume the fit (``fetch_checkpoint``).
    """
    return MLFlowLogger(experiment_name=str(cfg.registry.experiment), run_name=run_name,
                        tracking_uri=tracking_uri, tags=tags, run_id=run_id,
                        log_model="all" if log_checkpoints else False)


def fetch_checkpoint(client, run_id: str, dest: Path) -> bool:
    """Download the run's logged ``last.ckpt`` to ``dest``; False where the run has none (a local store)."""
    import tempfile

    from mlflow.exceptions import MlflowException

    dest.parent.mkdir(parents=True, exist_ok=True)
    try:
        with tempfile.TemporaryDirectory(dir=dest.parent) as tmp:
            Path(client.download_artifacts(run_id, CKPT_ARTIFACT, tmp)).replace(dest)  # whole or not at all
    except (MlflowException, OSError):
        return False
    print(f"resuming from the checkpoint logged to run {run_id}")
    return True


def build_trainer(cfg: DictConfig, component: str, ckpt_dir: Path,
                  logger: MLFlowLogger | bool, callbacks: list[Callback] = ()) -> L.Trainer:
    """The Trainer for ``component``: its ``max_steps`` / ``max_epochs`` / ``grad_clip``, checkpoints in ``ckpt_dir``.

    ``StopOnNonFinite(component)`` is always added before ``callbacks``: a diverged fit raises
    before any later callback (e.g. ``RegisterOnFitEnd``) sees it; ``GradClip`` comes after
    them. Counts are optimiser steps: Lightning counts chunks of ``steps_per_call(cfg,
    component)`` batches, which divides every step interval, so only an integer
    ``val_check_interval`` (a count of training batches to Lightning) is converted.
    """
    t = cfg.trainer
    section = cfg[component] if component in cfg else OmegaConf.create({})
    max_steps = int(section.get("max_steps", -1) or -1)
    max_epochs = section.get("max_epochs", None)
    if max_epochs is None:
        max_epochs = -1 if max_steps > 0 else None
    ckpt = ModelCheckpoint(dirpath=str(ckpt_dir), save_last=True, save_top_k=0,
                           every_n_train_steps=int(t.checkpoint_every_n_steps))
    kwargs = {}
    if t.val_check_interval is not None:
        val = t.val_check_interval
        kwargs["val_check_interval"] = val // steps_per_call(cfg, component) if isinstance(val, int) else val
        kwargs["check_val_every_n_epoch"] = None
    if t.limit_val_batches is not None:
        kwargs["limit_val_batches"] = t.limit_val_batches
    bar = bool(t.progress_bar) and sys.stderr.isatty()  # a file gets lines (StepLines), not redraws
    extra: list[Callback] = [StepProgressBar()] if bar else [StepLines(component)] if t.progress_bar else []
    if int(t.get("snapshot_every", 0) or 0) > 0:
        extra.append(Snapshots(int(t.snapshot_every), ckpt_dir / "snapshots"))
    clip = section.get("grad_clip", None)
    if clip is not None and float(clip) > 0:  # total gradient norm over all parameters
        extra.append(GradClip(float(clip)))
    return L.Trainer(
        accelerator=t.accelerator, devices=t.devices, strategy=t.strategy, num_nodes=t.num_nodes,
        precision=t.precision, max_steps=max_steps, max_epochs=max_epochs,
        log_every_n_steps=int(t.log_every_n_steps), enable_progress_bar=bar,
        enable_model_summary=False, deterministic=bool(t.deterministic),
        default_root_dir=str(ckpt_dir), logger=logger, callbacks=[ReleaseOnInterrupt(), ckpt, StopOnNonFinite(component), *callbacks, *extra],
        **kwargs)
