"""The five LightningModules: config instantiation, few-step fit, overfit, agent API, pickling."""

import pickle

import lightning as L
import numpy as np
import pytest
import torch

from lit_switch.components import COMPONENTS, build_component, datamodule_for
from lit_switch.config import load_config
from lit_switch.data.trajectory import Trajectory
from lit_switch.errors import UserError

NAMES = list(COMPONENTS)


pytestmark = pytest.mark.usefixtures("one_thread")  # conftest.py


def synthetic(n: int = 8, T: int = 30, seed: int = 0) -> list[Trajectory]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        obs = np.cumsum(rng.normal(0, 0.05, (T + 1, 59)), 0).astype(np.float32) + 1.0
        acts = np.tanh(rng.normal(size=(T, 9))).astype(np.float32)
        out.append(Trajectory(obs, acts, np.zeros(T, np.float32), np.zeros((T, 7), bool), None, ("kettle",)))
    return out


def small(name: str, *extra: str):
    cfg = load_config([f"{name}.batch_size=32", f"{name}.batches_per_epoch=5", f"{name}.val_batches=1",
                       f"{name}.val_fraction=0.25", *extra])
    dm = datamodule_for(name, cfg, synthetic())
    return cfg, dm, build_component(name, cfg, dm)


@pytest.mark.parametrize("name", NAMES)
def test_every_config_section_instantiates(name):
    cfg = load_config([])
    dm = datamodule_for(name, cfg, synthetic())
    m = build_component(name, cfg, dm)
    assert isinstance(m, COMPONENTS[name])
    assert m.hparams.lr == cfg[name].lr and m.hparams.state_dim == 30
    assert dm.batch_size == cfg[name].batch_size
    assert torch.allclose(m.state_mean, torch.from_numpy(dm.normalizer.mean))
    assert "state_mean" not in m.hparams  # statistics live in buffers, not hyperparameters


@pytest.mark.parametrize("name", NAMES)
def test_few_step_fit_logs_metrics(name):
    _, dm, m = small(name)
    trainer = L.Trainer(max_steps=5, accelerator="cpu", logger=False, enable_checkpointing=False, log_every_n_steps=1,
                        enable_progress_bar=False, enable_model_summary=False)
    trainer.fit(m, dm)
    assert trainer.global_step == 5
    keys = set(trainer.callback_metrics)
    assert {"train/loss", "val/loss"} <= keys
    extra = {"skill_vae": "val/kl", "distance": "val/accuracy", "classifier": "val/accuracy", "gcbc": "val/loss", "bc": "val/loss"}
    assert extra[name] in keys
    assert all(torch.isfinite(v) for v in trainer.callback_metrics.values())


@pytest.mark.parametrize("name", NAMES)
def test_overfits_a_fixed_batch(name):
    torch.manual_seed(0)
    _, dm, m = small(name)
    batch = dm.train_batch(np.random.default_rng(0))
    opt = m.configure_optimizers()
    m.train()
    losses = []
    for _ in range(60):
        loss, _ = m._shared_step(batch, "train")
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    first, last = np.mean(losses[:3]), np.mean(losses[-3:])
    assert last < 0.7 * first, f"{name}: loss {first:.4f} -> {last:.4f}"


def test_agent_api_shapes_and_pickle_round_trip():
    B = 4
    s, g = torch.randn(B, 30) + 1, torch.randn(B, 30) + 1
    mods = {name: small(name)[2].eval() for name in NAMES}
    vae = mods["skill_vae"]
    states, actions = torch.randn(B, 11, 30) + 1, torch.rand(B, 10, 9) * 2 - 1
    mu, log_std = vae.encode(states, actions)
    assert mu.shape == log_std.shape == (B, 10)
    assert torch.equal(vae.encode(states[:, :10], actions)[0], mu)  # H or H+1 states
    assert vae.decode(s, mu).shape == (B, 9)
    assert vae.infer_z(s, g).shape == (B, 10) and vae.infer_z(s, g, sample=False).shape == (B, 10)
    err = vae.reconstruction_error(states, actions)
    assert err.shape == (B,) and (err >= 0).all()
    a_hat = vae.decode(states[:, :10].reshape(-1, 30), mu.repeat_interleave(10, 0)).reshape(B, 10, 9)
    assert torch.allclose(err, ((a_hat - actions) ** 2).sum(-1).mean(-1), atol=1e-5)  # Algorithm 3
    d = mods["distance"]
    assert d.embed(s).shape == (B, 32)
    assert d.distance(s, g).shape == (B,) and torch.allclose(d.distance(s, s), torch.zeros(B))
    assert mods["gcbc"].act(s, g).shape == (B, 9) and mods["gcbc"].act(s, g).abs().max() <= 1
    assert mods["bc"].act(s).shape == (B, 9)
    assert torch.allclose(mods["bc"].act(s.double()), mods["bc"].act(s))  # float64 obs accepted
    assert torch.allclose(vae.reconstruction_error(states.double(), actions.double()), err)
    p = mods["classifier"].score(s, g)
    assert p.shape == (B,) and ((p > 0) & (p < 1)).all()

    outputs = {
        "skill_vae": lambda m: torch.cat([m.decode(s, m.infer_z(s, g, sample=False)), m.reconstruction_error(states, actions)[:, None]], 1),
        "distance": lambda m: m.distance(s, g),
        "gcbc": lambda m: m.act(s, g),
        "bc": lambda m: m.act(s),
        "classifier": lambda m: m.score(s, g),
    }
    with torch.no_grad():
        for name, m in mods.items():
            m2 = pickle.loads(pickle.dumps(m.export()))
            assert type(m2) is COMPONENTS[name] and not m2.training
            assert torch.equal(m2.state_mean, m.state_mean) and torch.equal(m2.state_std, m.state_std)
            assert torch.equal(outputs[name](m), outputs[name](m2)), name


def test_trained_module_pickles_and_checkpoint_restores_normaliser(tmp_path):
    _, dm, m = small("gcbc")
    trainer = L.Trainer(max_steps=3, accelerator="cpu", logger=False, enable_checkpointing=False,
                        enable_progress_bar=False, enable_model_summary=False, limit_val_batches=0)
    trainer.fit(m, dm)
    m2 = pickle.loads(pickle.dumps(m))  # after fit: no trainer or datamodule travels along
    assert m2._trainer is None
    trainer.save_checkpoint(tmp_path / "gcbc.ckpt")
    m3 = COMPONENTS["gcbc"].load_from_checkpoint(tmp_path / "gcbc.ckpt")
    assert torch.equal(m3.state_std, m.state_std) and not torch.equal(m3.state_std, torch.ones(30))
    s = torch.randn(2, 30)
    assert torch.allclose(m3.eval().act(s, s), m.eval().act(s, s))


def test_goal_offset_picks_the_goal_column():
    _, dm, m = small("skill_vae", "skill_vae.goal_offset=9")   # eq. 2 as printed: s_{t+H-1}
    batch = dm.train_batch(np.random.default_rng(0))
    seen = {}
    m.prior.forward = lambda s, g: (seen.setdefault("g", g), (torch.zeros(len(g), 10),) * 2)[1]
    m._shared_step(batch, "train")
    assert torch.allclose(seen["g"], m.normalize(batch["states"][:, 9]))


def test_bad_component_config_is_a_user_error():
    with pytest.raises(UserError, match="goal_offset"):
        small("skill_vae", "skill_vae.goal_offset=3")
    with pytest.raises(UserError, match="unknown component"):
        build_component("vae", load_config([]), None)


def _fit_params(name: str, seed: int) -> dict[str, torch.Tensor]:
    L.seed_everything(seed, verbose=False)  # what stages.pretrain does before building
    cfg, dm, m = small(name, f"seed={seed}")
    L.Trainer(max_steps=8, accelerator="cpu", logger=False, enable_checkpointing=False,
              enable_progress_bar=False, enable_model_summary=False).fit(m, dm)
    return {k: v.clone() for k, v in m.state_dict().items()}


@pytest.mark.parametrize("name", NAMES)
def test_a_seed_fixes_a_cpu_training_run(name):
    a, b, c = _fit_params(name, 0), _fit_params(name, 0), _fit_params(name, 1)
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert any(not torch.equal(a[k], c[k]) for k in a if a[k].is_floating_point())
