"""K optimiser steps per Lightning training step ("chunks"), with every count kept in optimiser steps.

Why: on one CPU core a bare step of a 2 x 400 MLP at batch 256 costs about 3.6 ms and
Lightning's per-batch bookkeeping (data fetch, batch hooks, result collection, logger and
checkpoint callbacks) about 1-1.5 ms more. With manual optimisation a ``training_step`` runs
``steps_per_call`` optimiser steps on a chunk of as many batches, so that bookkeeping is paid
once per chunk (bench/training_throughput.py, docs/benchmarks.md).

What is optimised does not change: the same batches in the same order (the DataModule draws a
chunk's batches one after the other from the same per-epoch generator), one
``zero_grad / backward / (clip) / step`` per batch through Lightning's own
``manual_backward`` and ``LightningOptimizer.step`` (so DDP's gradient reduction, precision
plugins and the ``on_before_optimizer_step`` hooks run per step as before).

Counts stay in optimiser steps:
- ``trainer.global_step`` counts ``LightningOptimizer.step`` calls under manual optimisation
  (``loops/training_epoch_loop.py``: ``manual_optimization.optim_step_progress``), so
  ``max_steps`` is optimiser steps; a chunk stops at ``max_steps`` (a final partial chunk) and
  at the first non-finite loss (``StopOnNonFinite`` then names that step).
- Lightning's logger x-axis and ``log_every_n_steps`` test use
  ``fit_loop.epoch_loop._batches_that_stepped`` (+1 per training batch); ``advance_log_step``
  adds the chunk's other steps, so it equals ``global_step`` and ``train/*`` / ``val/*`` are
  logged at the same steps as with one step per batch (also across a resume: the counter is in
  the checkpoint).
- ``steps_per_call`` returns a chunk size dividing ``log_every_n_steps``,
  ``checkpoint_every_n_steps``, ``batches_per_epoch`` and an integer ``val_check_interval``, so
  every step at which Lightning logs, checkpoints, validates or ends an epoch ends a chunk.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import torch
from omegaconf import DictConfig

from lit_switch.errors import UserError

if TYPE_CHECKING:
    from lit_switch.components.base import Component


def steps_per_call(cfg: DictConfig, component: str) -> int:
    """Optimiser steps per Lightning training step for ``component``: ``trainer.steps_per_call``
    reduced to the largest divisor of it that also divides every cadence counted in steps
    (``log_every_n_steps``, ``checkpoint_every_n_steps``, the section's ``batches_per_epoch``,
    an integer ``val_check_interval``; 0 = off, no constraint)."""
    t = cfg.trainer
    k = t.get("steps_per_call", 1)
    k = 1 if k is None else int(k)
    if k < 1:
        raise UserError(f"trainer.steps_per_call={k}: give 1 (one optimiser step per Lightning step) or more")
    section = cfg[component] if component in cfg else {}
    cadences = [int(t.log_every_n_steps), int(t.checkpoint_every_n_steps), int(section.get("batches_per_epoch", 0) or 0)]
    val = t.get("val_check_interval", None)
    if isinstance(val, int) and not isinstance(val, bool):
        cadences.append(val)
    return math.gcd(k, *cadences)


def advance_log_step(module: Component, steps: int) -> None:
    """Count a chunk of ``steps`` optimiser steps on Lightning's logging step (it adds the last
    one itself after the batch), keeping it equal to ``global_step`` (see the module docstring)."""
    if steps > 1:
        module.trainer.fit_loop.epoch_loop._batches_that_stepped += steps - 1


def run_chunk(module: Component, batches: list[dict[str, torch.Tensor]]):
    """Optimiser steps on ``batches`` in order, at most up to ``trainer.max_steps`` and up to the
    first non-finite loss (decided over all DDP ranks, as ``StopOnNonFinite`` does, so the ranks
    stop together); return (steps done, last loss, its metrics, its batch)."""
    trainer = module.trainer
    opt = module.optimizers()
    left = trainer.max_steps - trainer.global_step if trainer.max_steps >= 0 else len(batches)
    done, loss, metrics, batch = 0, None, {}, None
    for batch in batches[:max(left, 0)]:
        loss, metrics = module._shared_step(batch, "train")
        opt.zero_grad()
        module.manual_backward(loss)
        opt.step()  # gradient clipping: stages.step_callbacks.GradClip (on_before_optimizer_step)
        done += 1
        if trainer.strategy.reduce_boolean_decision(not math.isfinite(loss.item()), all=False):
            break  # .item(): 0.2 us on CPU where torch.isfinite + bool took 5 us
    return done, loss, metrics, batch
