"""The skill VAE trains without diverging; a diverged fit stops and registers nothing.

(a) The default ``skill_vae`` configuration (batch 128, its optimiser and gradient clipping,
    through the project's ``build_trainer``) on states whose normalised values are heavy-tailed
    (objects that stay put and jump now and then, as kitchen objects do) stays finite and its
    eq. 2 prior term falls; FIST's RAdam without clipping blows up on the same data and seeds,
    so the test can fail (docs/components.md, "Why the skill VAE diverged and the fix").
(b) ``StopOnNonFinite`` turns a NaN loss into a UserError naming the component and the step,
    and ``pretrain`` then marks the run FAILED and registers nothing.
(c) ``log_and_register`` refuses a module with a NaN parameter or buffer; the registry stays empty.
"""

from __future__ import annotations

import math

import lightning as L
import mlflow
import numpy as np
import pytest
import torch

from lit_switch.components import SkillVAE, build_component, datamodule_for
from lit_switch.config import load_config
from lit_switch.data.trajectory import Trajectory
from lit_switch.errors import UserError
from lit_switch.registry import store
from lit_switch.registry.listing import list_versions
from lit_switch.registry.log import log_and_register
from lit_switch.stages import pretrain as P
from lit_switch.stages.resolve_fits import pretrain_spec
from lit_switch.stages.step_callbacks import GradClip
from lit_switch.stages.trainer import StopOnNonFinite, build_trainer

STEPS = 80  # the old optimiser went to NaN at step 3-4; the fixed one is checked well past that


pytestmark = pytest.mark.usefixtures("one_thread")  # conftest.py


def jumpy(n: int = 12, T: int = 200, seed: int = 0) -> list[Trajectory]:
    """Robot dims (9) a smooth random walk; the rest piecewise constant with rare N(0, 2) jumps
    (1% of steps): after normalisation many states sit many stds from the mean."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        jumps = rng.normal(0, 2.0, (T + 1, 59)) * (rng.random((T + 1, 59)) < 0.01)
        walk = np.cumsum(rng.normal(0, 0.02, (T + 1, 59)), 0) * (np.arange(59) < 9)
        obs = (np.cumsum(jumps, 0) + walk).astype(np.float32)
        acts = np.tanh(rng.normal(size=(T, 9))).astype(np.float32)
        out.append(Trajectory(obs, acts, np.zeros(T, np.float32), np.zeros((T, 7), bool), None, ("kettle",)))
    return out


class _Record(L.Callback):
    def __init__(self) -> None:
        self.loss: list[float] = []
        self.prior: list[float] = []

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx) -> None:
        self.loss.append(float(outputs["loss"]))
        self.prior.append(float(trainer.callback_metrics["train/prior"]))


def _fit(seed: int, tmp_path, *overrides: str) -> _Record:
    """The default skill_vae section (batch 128, optimiser, grad_clip) for STEPS steps, as pretrain fits it."""
    cfg = load_config([f"seed={seed}", f"skill_vae.max_steps={STEPS}", "trainer.progress_bar=false",
                       "trainer.log_every_n_steps=1", *overrides])
    assert cfg.skill_vae.batch_size == 128
    L.seed_everything(seed, workers=True, verbose=False)
    dm = datamodule_for("skill_vae", cfg, jumpy())
    model = build_component("skill_vae", cfg, dm)
    rec = _Record()
    build_trainer(cfg, "skill_vae", tmp_path, logger=False, callbacks=[rec]).fit(model, datamodule=dm)
    return rec


def test_default_config_uses_adam_and_clipping(tmp_path):
    cfg = load_config([])
    assert cfg.skill_vae.optimizer == "adam" and cfg.skill_vae.grad_clip > 0
    trainer = build_trainer(cfg, "skill_vae", tmp_path, logger=False)
    # total-norm clipping by the GradClip callback (Lightning's gradient_clip_val refuses manual
    # optimisation; tests/test_chunked_training.py: the same weights as gradient_clip_val gave)
    assert [c.max_norm for c in trainer.callbacks if isinstance(c, GradClip)] == [cfg.skill_vae.grad_clip]
    assert any(isinstance(c, StopOnNonFinite) for c in trainer.callbacks)
    unclipped = build_trainer(load_config(["skill_vae.grad_clip=null"]), "skill_vae", tmp_path, logger=False)
    assert not any(isinstance(c, GradClip) for c in unclipped.callbacks)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_default_skill_vae_stays_finite_and_its_prior_falls(seed, tmp_path):
    rec = _fit(seed, tmp_path)
    assert len(rec.loss) == STEPS and all(math.isfinite(x) for x in rec.loss + rec.prior)
    first, last = np.mean(rec.prior[:3]), np.mean(rec.prior[-10:])
    assert last < 0.5 * first, f"seed {seed}: prior {first:.3g} -> {last:.3g}"
    assert max(rec.loss) <= rec.loss[0] * 1.01  # no early blow-up: the first loss is the largest


@pytest.mark.parametrize("seed", [0, 1])
def test_fists_radam_without_clipping_blows_up_on_the_same_data(seed, tmp_path):
    """The old setting on the same data and seeds: evidence that the test above can fail."""
    with pytest.raises(UserError, match=r"^skill_vae: loss is non-finite \(nan\) at step [1-9]:"):
        _fit(seed, tmp_path, "skill_vae.optimizer=radam", "skill_vae.grad_clip=null")


# --- (b) a non-finite loss stops the fit ----------------------------------------------------


class _TurnsNaN(L.LightningModule):
    """A one-Linear module whose loss is NaN from step ``at`` on."""

    def __init__(self, at: int) -> None:
        super().__init__()
        self.at = at
        self.net = torch.nn.Linear(2, 1)

    def training_step(self, batch, batch_idx):
        loss = self.net(batch[0]).pow(2).mean()
        return loss * float("nan") if self.global_step >= self.at else loss

    def configure_optimizers(self):
        return torch.optim.SGD(self.parameters(), lr=0.1)

    def train_dataloader(self):
        data = torch.utils.data.TensorDataset(torch.randn(64, 2))
        return torch.utils.data.DataLoader(data, batch_size=8)


def test_stop_on_non_finite_names_component_and_step(smoke_cfg, tmp_path):
    trainer = build_trainer(smoke_cfg(), "tiny", tmp_path, logger=False)
    with pytest.raises(UserError, match=r"^tiny: loss is non-finite \(nan\) at step 3: .*tiny\.grad_clip") as e:
        trainer.fit(_TurnsNaN(at=3))
    assert "\n" not in str(e.value)
    assert trainer.global_step == 4  # stopped right after the step whose loss was NaN


def test_a_diverged_pretrain_fails_its_run_and_registers_nothing(mlflow_store, smoke_cfg, fake_dataset,
                                                                  monkeypatch, capsys):
    step = SkillVAE._shared_step

    def diverging(self, batch, stage):
        loss, metrics = step(self, batch, stage)
        return (loss * float("inf") if self.global_step >= 7 and stage == "train" else loss), metrics

    monkeypatch.setattr(SkillVAE, "_shared_step", diverging)
    cfg = smoke_cfg(f"out={fake_dataset}", "components=[skill_vae,bc]")
    with pytest.raises(UserError, match=r"^skill_vae: loss is non-finite \(inf\) at step 7:"):
        P.pretrain(pretrain_spec(cfg))
    assert list_versions(cfg, ("skill_vae", "bc")) == []  # bc never started either
    assert not list(mlflow_store.rglob("MLmodel"))
    runs = mlflow.search_runs(search_all_experiments=True, output_format="list")
    assert [(r.data.tags["component"], r.info.status) for r in runs] == [("skill_vae", "FAILED")]

    from lit_switch.cli import main

    assert main(["pretrain", "preset=smoke", f"out={fake_dataset}", "components=[skill_vae]",
                 "trainer.progress_bar=false"]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.startswith("lit-switch: error:")]
    assert len(err) == 1 and "skill_vae: loss is non-finite (inf) at step 7" in err[0]
    assert list_versions(cfg, ("skill_vae",)) == []


# --- (c) the registry refuses non-finite modules --------------------------------------------


def _run(cfg) -> str:
    return store.client(cfg).create_run(store.experiment_id(cfg, str(cfg.registry.experiment))).info.run_id


@pytest.mark.parametrize("where", ["parameter", "buffer"])
def test_registry_refuses_a_non_finite_module(mlflow_store, smoke_cfg, where):
    cfg = smoke_cfg()
    net = torch.nn.Sequential(torch.nn.Linear(3, 2), torch.nn.BatchNorm1d(2))
    with torch.no_grad():
        if where == "parameter":
            net[0].weight[1, 2] = float("nan")
        else:
            net[1].running_var[0] = float("inf")
    bad = "0.weight" if where == "parameter" else "1.running_var"
    run_id = _run(cfg)
    with pytest.raises(UserError, match=rf"^gcbc: refusing to register a module with a non-finite tensor '{bad}'"):
        log_and_register(cfg, net, "gcbc", run_id, {})
    c = store.client(cfg)
    assert c.search_registered_models() == [] and c.search_model_versions("name='lit-switch-gcbc'") == []
    assert c.list_artifacts(run_id) == [] and not list(mlflow_store.rglob("MLmodel"))
    with torch.no_grad():  # the same module, made finite, registers
        net[0].weight.nan_to_num_(0.0)
        net[1].running_var.fill_(1.0)
    assert log_and_register(cfg, net, "gcbc", run_id, {}) == 1
