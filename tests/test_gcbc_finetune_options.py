"""The fine-tuning and look-up options of the human world's GCBC sweep: a forward look-up window
(``retrieval.window``), the switches' hand-over on a stall (``switch.stall``, its rule in
tests/test_agents_switch_rules.py), L2-SP toward the pretrained weights (``finetune.gcbc.l2sp``) and noise on
the demo rows' arm joints with their labels kept (``finetune.gcbc.demo_noise``). Each is off at
null, and a bad value is a one-line error before anything is fitted or stored."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lit_switch.agents.retrieval import GoalRetriever
from lit_switch.errors import UserError


class _Identity:
    @staticmethod
    def normalize(x):
        return x


def _line(T: int = 30) -> torch.Tensor:
    """A demo of T+1 states along one axis, state i at x = i."""
    s = torch.zeros(T + 1, 3)
    s[:, 0] = torch.arange(T + 1, dtype=torch.float32)
    return s


def test_the_window_keeps_progress_from_jumping_back_or_far_ahead():
    demo = _line()
    whole = GoalRetriever(demo, horizon=2, metric="euclidean", normalizer=_Identity())
    win = GoalRetriever(demo, horizon=2, metric="euclidean", normalizer=_Identity(), window=3)
    at = lambda *xs: torch.tensor([[x, 0.0, 0.0] for x in xs])  # noqa: E731
    assert whole.lookup(at(20.0, 1.0))[0].tolist() == [20, 1]      # the paper's: anywhere in the demo
    assert win.lookup(at(20.0, 1.0))[0].tolist() == [3, 1]         # from index 0: at most 3 steps ahead
    assert win.lookup(at(0.0, 0.0))[0].tolist() == [3, 1]          # never back
    idx, goal = win.lookup(at(5.0, 2.2))
    assert idx.tolist() == [5, 2] and goal.tolist() == [7, 4]       # per episode, then H ahead
    win2 = GoalRetriever(demo, horizon=2, metric="euclidean", normalizer=_Identity(), window=3)
    assert win2.lookup(at(2.0))[0].tolist() == [2]                  # a new retriever (a new block) starts at 0
    with pytest.raises(UserError, match="retrieval.window=0 must be >= 1"):
        GoalRetriever(demo, horizon=2, metric="euclidean", normalizer=_Identity(), window=0)


def test_a_bad_window_is_refused_with_the_evaluation_settings(smoke_cfg):
    from lit_switch.stages.resolve import agent_settings, check_settings

    assert agent_settings(smoke_cfg()).window is None
    assert agent_settings(smoke_cfg("retrieval.window=20")).window == 20
    with pytest.raises(UserError, match=r"retrieval.window=-1: must be >= 1"):
        check_settings(smoke_cfg("retrieval.window=-1"))


def _trajs(n: int, T: int = 40, seed: int = 0):
    from lit_switch.data.trajectory import Trajectory

    rng = np.random.default_rng(seed)
    return [Trajectory(observations=rng.normal(size=(T + 1, 59)).astype(np.float32),
                       actions=rng.uniform(-1, 1, size=(T, 9)).astype(np.float32), rewards=np.zeros(T, np.float32),
                       completions=np.zeros((T, 7), bool), object_state=None, tasks=("microwave",)) for _ in range(n)]


def test_demo_noise_moves_the_demo_rows_arm_joints_only_and_keeps_their_labels():
    from lit_switch.data.datamodule import KitchenDataModule

    def batch(noise):
        dm = KitchenDataModule(_trajs(4), "gcbc", batch_size=20, seed=0, val_fraction=0.0, demos=_trajs(1, seed=9),
                               demo_share=0.25, demo_noise=noise)
        return dm.train_batch(np.random.default_rng(0))

    clean, noisy = batch(0.0), batch(0.05)
    off, demo = slice(0, 15), slice(15, 20)
    for k in ("state", "goal", "action"):
        assert torch.equal(clean[k][off], noisy[k][off])          # the offline rows as they were
    assert torch.equal(clean["goal"][demo], noisy["goal"][demo]) and torch.equal(clean["action"][demo], noisy["action"][demo])
    d = noisy["state"][demo] - clean["state"][demo]
    assert torch.equal(d[:, 7:], torch.zeros_like(d[:, 7:]))      # objects and gripper untouched
    assert 0.01 < float(d[:, :7].std()) < 0.1                      # the arm's 7 joints, sigma 0.05
    with pytest.raises(UserError, match="demo_noise=0.1 applies to gcbc and bc only"):
        KitchenDataModule(_trajs(4), "skill_vae", batch_size=8, seed=0, val_fraction=0.0, demo_noise=0.1)


def test_l2sp_adds_alpha_times_the_distance_from_the_start_to_each_gradient():
    from lit_switch.stages.l2sp import L2SP

    m = torch.nn.Linear(2, 1)
    cb = L2SP(0.5)
    cb.on_fit_start(None, m)
    with torch.no_grad():
        m.weight += 2.0
    m.weight.grad = torch.zeros_like(m.weight)
    m.bias.grad = torch.ones_like(m.bias)
    cb.on_before_optimizer_step(None, m, None)
    assert torch.allclose(m.weight.grad, torch.full_like(m.weight, 1.0))   # 0.5 x 2
    assert torch.allclose(m.bias.grad, torch.ones_like(m.bias))           # at its start: no pull


def test_l2sp_holds_the_fine_tuned_gcbc_near_the_pretrained_one(pretrained):
    from lit_switch.registry.load import load_component
    from lit_switch.stages.finetune import finetune
    from lit_switch.stages.resolve_fits import finetune_spec

    def weights(uri):
        return torch.cat([p.detach().flatten() for p in load_component(uri, cfg=pretrained()).parameters()])

    def fit(*extra):
        out = finetune(finetune_spec(pretrained("finetune.components=[gcbc]", "finetune.evaluate=false",
                                                "finetune.gcbc.max_steps=30", "finetune.gcbc.ema=null",
                                                "finetune.gcbc.lr=1e-2", *extra)))
        rec, = out["components"]
        return weights(f"models:/lit-switch-gcbc/{rec['version']}"), rec

    start = weights(fit()[1]["finetuned_from"])
    free, _ = fit()
    held, rec = fit("finetune.gcbc.l2sp=100.0", "finetune.gcbc.demo_noise=0.03")
    assert torch.isfinite(held).all()
    assert float((held - start).norm()) < 0.5 * float((free - start).norm())
    from lit_switch.registry.store import client

    assert client(pretrained()).get_run(rec["run_id"]).data.params["ft.l2sp"] == "100.0"


@pytest.mark.parametrize("bad, msg", [("finetune.gcbc.l2sp=-1", r"finetune.gcbc.l2sp=-1: give a penalty weight > 0"),
                                      ("finetune.gcbc.demo_noise=-0.1", r"finetune.gcbc.demo_noise=-0.1: give a sigma >= 0")])
def test_a_bad_l2sp_or_noise_is_refused_before_the_store_is_touched(smoke_cfg, bad, msg):
    from lit_switch.stages.resolve_fits import finetune_spec

    with pytest.raises(UserError, match=msg):
        finetune_spec(smoke_cfg("finetune.components=[gcbc]", bad))


def test_the_new_settings_at_null_keep_the_earlier_keys(smoke_cfg):
    from omegaconf import open_dict

    from lit_switch.paper.runner import settings_digest
    from lit_switch.stages.finetune import finetune_key

    def key(cfg):
        return finetune_key(cfg, "gcbc", "models:/lit-switch-gcbc/1", "demo", "data")

    before = smoke_cfg()
    with open_dict(before):
        for k in ("l2sp", "demo_noise"):
            del before.finetune.gcbc[k]
            del before.finetune.bc[k]
        del before.retrieval["window"]
        del before.switch["stall"]
        del before.switch["vae_stall"]
    assert key(smoke_cfg()) == key(before)
    assert key(smoke_cfg("finetune.gcbc.l2sp=0.1")) != key(before)
    assert key(smoke_cfg("finetune.gcbc.demo_noise=0.03")) != key(before)
    assert settings_digest(smoke_cfg(), "c") == settings_digest(before, "c")      # make paper's stored jobs stay valid
    assert settings_digest(smoke_cfg("retrieval.window=20"), "c") != settings_digest(before, "c")
    assert settings_digest(smoke_cfg("switch.stall=20"), "c") != settings_digest(before, "c")
    assert settings_digest(smoke_cfg("switch.vae_stall=10"), "c") != settings_digest(before, "c")
