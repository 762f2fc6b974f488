"""Chunked manual optimisation (``components.chunking``) changes nothing that is optimised or counted.

Every component, fitted through ``build_trainer`` with 5 optimiser steps per Lightning training
step, ends with bit-identical weights, the same logged curves (steps and values), the same
checkpoint steps and the same step count as the old path: automatic optimisation, one batch
per step, Lightning's own gradient clipping. So the RNG draw order does not change (the
DataModule draws a chunk's batches one after the other from the same generator; the skill VAE's
torch draws come in the same order). A final partial chunk stops at ``max_steps``; a NaN
mid-chunk stops at its step; a resume mid-epoch gives the weights of one step per batch.
"""

from __future__ import annotations

import lightning as L
import pytest
import torch
from lightning.pytorch.callbacks import ModelCheckpoint
from lightning.pytorch.loggers import Logger
from test_components import synthetic

from lit_switch.components import COMPONENTS, GCBC, build_component, datamodule_for
from lit_switch.components.chunking import steps_per_call
from lit_switch.config import load_config
from lit_switch.errors import UserError
from lit_switch.stages.step_callbacks import GradClip, StepProgressBar
from lit_switch.stages.trainer import LAST_CKPT, build_trainer

pytestmark = pytest.mark.usefixtures("one_thread")  # conftest.py

STEPS = 23  # 4 chunks of 5 and a partial one of 3


def _cfg(name: str, k: int, *extra: str):
    """Epochs of 20 steps, validation, checkpoint every 10 steps, curves every 5: K = 5 fits all."""
    clip = ("skill_vae.grad_clip=0.5",) if name == "skill_vae" else ()  # small enough to clip
    return load_config([f"{name}.batch_size=32", f"{name}.batches_per_epoch=20", f"{name}.val_batches=1",
                        f"{name}.val_fraction=0.25", f"{name}.max_steps={STEPS}", "trainer.log_every_n_steps=5",
                        "trainer.checkpoint_every_n_steps=10", "trainer.val_check_interval=10",
                        "trainer.progress_bar=false", f"trainer.steps_per_call={k}", *clip, *extra])


class _Capture(Logger):
    """Every (step, metrics) a logger receives."""

    def __init__(self) -> None:
        super().__init__()
        self.rows: list[tuple[int, dict]] = []

    @property
    def name(self) -> str:
        return "capture"

    @property
    def version(self) -> int:
        return 0

    def log_hyperparams(self, *args, **kwargs) -> None:
        pass

    def log_metrics(self, metrics, step=None) -> None:
        self.rows.append((step, dict(sorted(metrics.items()))))


class _Count(L.Callback):
    """Optimiser steps taken, the global_step of each checkpoint, and where the fit started."""

    def __init__(self, crash_at: int | None = None) -> None:
        self.steps, self.saved, self.first, self.crash_at = 0, [], None, crash_at

    def on_train_batch_start(self, trainer, *args) -> None:
        self.first = trainer.global_step if self.first is None else self.first

    def on_before_optimizer_step(self, *args) -> None:
        self.steps += 1

    def on_save_checkpoint(self, trainer, *args) -> None:
        self.saved.append(trainer.global_step)

    def on_train_batch_end(self, trainer, *args) -> None:
        if trainer.global_step == self.crash_at:
            raise RuntimeError("simulated crash")


class _Automatic:
    """The path before chunking: automatic optimisation, one batch per training step."""

    automatic_optimization = True

    def training_step(self, batch, batch_idx):
        loss, metrics = self._shared_step(batch, "train")
        if self.trainer._logger_connector.should_update_logs:
            self._log_metrics({"loss": loss, **metrics}, "train", len(next(iter(batch.values()))))
        return loss


def _build(name: str, cfg):
    L.seed_everything(0, verbose=False)
    dm = datamodule_for(name, cfg, synthetic())
    return dm, build_component(name, cfg, dm)


def _fit(name: str, k: int, path, *extra: str, crash_at: int | None = None, resume: bool = False):
    cfg = _cfg(name, k, *extra)
    dm, m = _build(name, cfg)
    log, count = _Capture(), _Count(crash_at)
    trainer = build_trainer(cfg, name, path, log, [count])
    trainer.fit(m, datamodule=dm, ckpt_path=str(path / LAST_CKPT) if resume else None)
    return trainer, m, log, count


def _reference(name: str, path):
    """The old build_trainer (Lightning's gradient clipping) on the old module path, K = 1."""
    cfg = _cfg(name, 1)
    dm, m = _build(name, cfg)
    m.__class__ = type(f"Old{type(m).__name__}", (_Automatic, type(m)), {})
    clip = cfg[name].get("grad_clip", None)
    log, count = _Capture(), _Count()
    trainer = L.Trainer(max_steps=STEPS, max_epochs=-1, log_every_n_steps=5, val_check_interval=10,
                        check_val_every_n_epoch=None, gradient_clip_val=clip, gradient_clip_algorithm="norm",
                        logger=log, enable_progress_bar=False, enable_model_summary=False, default_root_dir=str(path),
                        callbacks=[ModelCheckpoint(dirpath=str(path), save_last=True, save_top_k=0,
                                                   every_n_train_steps=10), count])
    trainer.fit(m, datamodule=dm)
    return trainer, m, log, count


def _same_weights(a: torch.nn.Module, b: torch.nn.Module) -> bool:
    sa, sb = a.state_dict(), b.state_dict()
    return sa.keys() == sb.keys() and all(torch.equal(sa[k], sb[k]) for k in sa)


@pytest.mark.parametrize("name", list(COMPONENTS))
def test_chunks_give_the_weights_curves_and_checkpoints_of_one_step_per_batch(name, tmp_path):
    ref = _reference(name, tmp_path / "ref")
    for k in (1, 5):
        trainer, m, log, count = _fit(name, k, tmp_path / f"k{k}")
        assert trainer.datamodule.steps_per_call == k
        assert trainer.global_step == count.steps == STEPS  # the partial last chunk stops at max_steps
        assert _same_weights(m, ref[1]), f"{name}: K={k} trained other weights"
        assert log.rows == ref[2].rows, f"{name}: K={k} logged other curves"
        assert count.saved == ref[3].saved == [10, 20]
    steps = sorted({s for s, row in log.rows if "train/loss" in row})
    assert steps == [4, 9, 14, 19]  # the 0-based optimiser step, every log_every_n_steps
    assert sorted({s for s, row in log.rows if "val/loss" in row}) == [9, 19]  # every val_check_interval steps


def test_grad_clip_is_a_callback_and_binds(tmp_path):
    """skill_vae.grad_clip=0.5 clips (the weights differ from unclipped ones); null adds no callback."""
    clipped = _fit("skill_vae", 5, tmp_path / "a")
    assert [c.max_norm for c in clipped[0].callbacks if isinstance(c, GradClip)] == [0.5]
    free = _fit("skill_vae", 5, tmp_path / "b", "skill_vae.grad_clip=null")
    assert not any(isinstance(c, GradClip) for c in free[0].callbacks)
    assert not _same_weights(clipped[1], free[1])


def test_a_non_finite_loss_mid_chunk_stops_at_its_step(tmp_path, monkeypatch):
    step = GCBC._shared_step

    def nan_from_step_7(self, batch, stage):
        loss, metrics = step(self, batch, stage)
        return (loss * float("nan") if self.global_step >= 7 and stage == "train" else loss), metrics

    monkeypatch.setattr(GCBC, "_shared_step", nan_from_step_7)
    cfg = _cfg("gcbc", 5)
    dm, m = _build("gcbc", cfg)
    trainer = build_trainer(cfg, "gcbc", tmp_path, logger=False)
    with pytest.raises(UserError, match=r"^gcbc: loss is non-finite \(nan\) at step 7:"):
        trainer.fit(m, datamodule=dm)
    assert trainer.global_step == 8  # the chunk of steps 5-9 stopped after step 7


def test_a_resume_mid_epoch_gives_the_weights_of_one_step_per_batch(tmp_path):
    """Crash at step 15, resume from the step-10 last.ckpt (mid-epoch: epochs are 20 steps)."""
    out = {}
    for k in (1, 5):
        path = tmp_path / f"k{k}"
        with pytest.raises(RuntimeError, match="simulated crash"):
            _fit("gcbc", k, path, crash_at=15)
        trainer, m, log, count = _fit("gcbc", k, path, resume=True)
        assert (count.first, trainer.global_step, count.steps) == (10, STEPS, STEPS - 10)
        out[k] = (m, log.rows)
    assert _same_weights(out[1][0], out[5][0])
    assert out[1][1] == out[5][1]


def test_a_resume_with_another_chunk_size_is_refused(tmp_path):
    with pytest.raises(RuntimeError, match="simulated crash"):
        _fit("bc", 5, tmp_path, crash_at=15)
    with pytest.raises(UserError, match="written with 5 optimiser steps per training step, this run uses 1"):
        _fit("bc", 1, tmp_path, resume=True)


def test_steps_per_call_divides_every_cadence():
    assert steps_per_call(load_config(["preset=default"]), "gcbc") == 50  # log 50, checkpoint 500, epoch 1000
    assert steps_per_call(load_config(["preset=smoke"]), "gcbc") == 5     # log 5, checkpoint 10, epoch 10
    assert steps_per_call(load_config(["trainer.steps_per_call=25", "trainer.log_every_n_steps=0"]), "bc") == 25
    assert steps_per_call(load_config(["trainer.steps_per_call=25", "trainer.val_check_interval=30"]), "bc") == 5
    assert steps_per_call(load_config(["trainer.steps_per_call=10", "bc.batches_per_epoch=7"]), "bc") == 1
    with pytest.raises(UserError, match="steps_per_call=0"):
        steps_per_call(load_config(["trainer.steps_per_call=0"]), "bc")


def test_the_progress_bar_counts_optimiser_steps(tmp_path, monkeypatch):
    import sys

    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)  # a terminal: the tqdm bar
    seen = []

    class _Look(L.Callback):
        def on_train_epoch_end(self, trainer, *args) -> None:
            bar = next(c for c in trainer.callbacks if isinstance(c, StepProgressBar)).train_progress_bar
            seen.append((bar.n, bar.total))

    cfg = _cfg("bc", 5, "trainer.progress_bar=true")
    dm, m = _build("bc", cfg)
    build_trainer(cfg, "bc", tmp_path, logger=False, callbacks=[_Look()]).fit(m, datamodule=dm)
    assert seen == [(20, 20), (3, 3)]  # epoch 0: 20 steps; epoch 1: the 3 left to max_steps


def test_a_fit_written_to_a_file_prints_lines_of_optimiser_steps(tmp_path, capsys):
    """stderr not a terminal (pytest's capture): StepLines, no carriage returns."""
    from lit_switch.stages.step_callbacks import StepLines

    cfg = _cfg("bc", 5, "trainer.progress_bar=true")
    dm, m = _build("bc", cfg)
    trainer = build_trainer(cfg, "bc", tmp_path, logger=False)
    assert any(isinstance(c, StepLines) for c in trainer.callbacks)
    assert not any(isinstance(c, StepProgressBar) for c in trainer.callbacks)
    trainer.fit(m, datamodule=dm)
    err = capsys.readouterr().err
    assert "\r" not in err and "fit bc: 23/23 steps (100%)" in err
