"""KitchenDataModule: batch shapes per component, split, normaliser, demo mixing, determinism."""

from types import SimpleNamespace

import numpy as np
import pytest
import torch

from lit_switch.data import samplers as S
from lit_switch.data.datamodule import KitchenDataModule
from lit_switch.data.normalization import Normalizer
from lit_switch.data.trajectory import Trajectory, state_view
from lit_switch.errors import UserError


def synthetic(n: int, T: int, seed: int = 0, offset: float = 0.0) -> list[Trajectory]:
    """Random walks of the right shapes; each episode's state carries its id in dim 0 + offset."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        obs = np.cumsum(rng.normal(0, 0.05, (T + 1, 59)), 0).astype(np.float32)
        obs[:, 0] = offset + i
        obs[:, 1] = np.arange(T + 1)  # the step index, to check window geometry
        acts = np.tanh(rng.normal(size=(T, 9))).astype(np.float32)
        out.append(Trajectory(obs, acts, np.zeros(T, np.float32), np.zeros((T, 7), bool), None, ("microwave",)))
    return out


def dm_for(component: str, **kw) -> KitchenDataModule:
    args = {"batch_size": 32, "seed": 0, "val_fraction": 0.2, "batches_per_epoch": 3, "val_batches": 2}
    args.update(kw)
    return KitchenDataModule(synthetic(10, 30), component, **args)


SHAPES = {
    "skill_vae": {"states": (32, 11, 30), "actions": (32, 10, 9)},
    "distance": {"anchor": (32, 30), "positive": (32, 30)},
    "gcbc": {"state": (32, 30), "goal": (32, 30), "action": (32, 9)},
    "bc": {"state": (32, 30), "action": (32, 9)},
    "classifier": {"state": (32, 30), "goal": (32, 30), "label": (32,), "kind": (32,)},
}


@pytest.mark.parametrize("component", list(SHAPES))
def test_batch_shapes_and_loaders(component):
    dm = dm_for(component)
    assert dm.state_dim == 30 and dm.action_dim == 9
    loader = dm.train_dataloader()
    batches = list(loader)
    assert len(batches) == 3
    assert {k: tuple(v.shape) for k, v in batches[0].items()} == SHAPES[component]
    val = list(dm.val_dataloader())
    assert len(val) == 2
    for a, b in zip(val, list(dm.val_dataloader()), strict=True):  # the same val batches every pass
        assert all(torch.equal(a[k], b[k]) for k in a)
    key = next(iter(batches[0]))
    second = list(loader)
    assert not torch.equal(batches[0][key], second[0][key])  # the next epoch: fresh batches
    resumed = dm_for(component)
    resumed.trainer = SimpleNamespace(current_epoch=1)       # a run resumed at epoch 1
    assert torch.equal(next(iter(resumed.train_dataloader()))[key], second[0][key])


def test_windows_geometry_in_batches():
    sk = dm_for("skill_vae").train_batch(np.random.default_rng(0))
    step, ep = sk["states"][..., 1], sk["states"][..., 0]
    assert (step.diff(dim=1) == 1).all() and (ep == ep[:, :1]).all()  # consecutive, one episode
    g = dm_for("gcbc").train_batch(np.random.default_rng(0))
    h = g["goal"][:, 1] - g["state"][:, 1] + 1                        # H' = goal step - t + 1
    assert (g["goal"][:, 0] == g["state"][:, 0]).all() and h.min() >= 5 and h.max() <= 20
    d = dm_for("distance").train_batch(np.random.default_rng(0))
    k = d["positive"][:, 1] - d["anchor"][:, 1]
    assert (d["positive"][:, 0] == d["anchor"][:, 0]).all() and k.min() >= 1 and k.max() <= 10


def test_classifier_batch_fakes_and_labels():
    dm = dm_for("classifier", batch_size=300)
    b = dm.train_batch(np.random.default_rng(0))
    assert torch.bincount(b["kind"]).tolist() == [100, 100, 100]
    assert torch.equal(b["label"], (b["kind"] == 0).float())
    pos = b["kind"] == 0
    assert (b["state"][pos, 0] == b["goal"][pos, 0]).all()            # same episode
    fake = b["kind"] == 2
    lo, hi = (torch.from_numpy(x) for x in dm.fake_params)
    # exactly one of (state, goal) of a fake sample is off the data (dim 0 is an integer id there)
    s_fake = (b["state"][fake, 0] != b["state"][fake, 0].round())
    g_fake = (b["goal"][fake, 0] != b["goal"][fake, 0].round())
    assert (s_fake ^ g_fake).all()
    assert ((b["state"][fake] >= lo) & (b["state"][fake] <= hi)).all()


def test_split_is_by_episode_and_normaliser_from_train_only():
    trajs = synthetic(10, 30)
    dm = KitchenDataModule(trajs, "bc", batch_size=16, seed=3, val_fraction=0.2)
    assert set(dm.train_ids).isdisjoint(dm.val_ids) and len(dm.val_ids) == 2
    train_states = np.concatenate([state_view(trajs[i].observations) for i in dm.train_ids])
    ref = Normalizer.fit(train_states)
    assert np.allclose(dm.normalizer.mean, ref.mean) and np.allclose(dm.normalizer.std, ref.std)
    val_eps = set(dm.val.states[:, 0].unique().tolist())
    assert val_eps == {float(i) for i in dm.val_ids}


def test_normalizer_round_trip():
    x = np.random.default_rng(0).normal(3, 2, (100, 4)).astype(np.float32)
    x[:, 3] = 1.0                                        # a constant dim: std floored
    n = Normalizer.fit(x)
    assert n.std[3] == pytest.approx(1e-2)
    assert np.allclose(n.denormalize(n.normalize(x)), x, atol=1e-5)
    m = Normalizer.from_dict(n.to_dict())
    assert np.array_equal(m.mean, n.mean) and np.array_equal(m.std, n.std)
    with pytest.raises(UserError):
        Normalizer.from_dict({"mean": [0.0]})


def test_demo_mixing_share():
    demos = synthetic(2, 30, seed=1, offset=1000.0)
    dm = KitchenDataModule(synthetic(10, 30), "gcbc", batch_size=256, seed=0, demos=demos, demo_share=0.02)
    b = dm.train_batch(np.random.default_rng(0))
    from_demo = b["state"][:, 0] >= 1000
    assert from_demo.sum() == 5 and from_demo[-5:].all()   # 2% of 256, the last rows
    assert (b["goal"][:, 0] >= 1000).sum() == 5             # goals relabelled within the demo
    assert (dm.val_batch(np.random.default_rng(0))["state"][:, 0] < 1000).all()
    with pytest.raises(UserError, match="demos"):
        KitchenDataModule(synthetic(10, 30), "gcbc", batch_size=256, seed=0, demo_share=0.02)


def test_determinism_per_seed():
    a = next(iter(dm_for("classifier").train_dataloader()))
    b = next(iter(dm_for("classifier").train_dataloader()))
    c = next(iter(dm_for("classifier", seed=1).train_dataloader()))
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not torch.equal(a["state"], c["state"])


def test_batches_are_the_buffer_rows_torch_indexing_picks():
    """``sample`` gathers in numpy: the same batches as the torch indexing it replaced."""
    dm, rng, twin = dm_for("classifier"), np.random.default_rng(3), np.random.default_rng(3)
    batch, buf = dm.train_batch(rng), dm.train
    ix = S.classifier_batch(buf.table, dm.classifier_horizon, 32, buf.n_rows, twin)
    n_fs = int(ix.fake_state.sum())
    fakes = torch.from_numpy(S.fake_states(dm.fake_params, dm.fake_distribution, n_fs + int(ix.fake_goal.sum()), twin))
    state, goal = buf.states[torch.from_numpy(ix.state)], buf.states[torch.from_numpy(ix.goal)]
    state[torch.from_numpy(ix.fake_state)] = fakes[:n_fs]
    goal[torch.from_numpy(ix.fake_goal)] = fakes[n_fs:]
    assert torch.equal(batch["state"], state) and torch.equal(batch["goal"], goal)
    dm = dm_for("skill_vae")
    s_rows, a_rows = S.skill_windows(dm.train.table, 10, 32, np.random.default_rng(4))
    batch = dm.train_batch(np.random.default_rng(4))
    assert torch.equal(batch["states"], dm.train.states[torch.from_numpy(s_rows)])
    assert torch.equal(batch["actions"], dm.train.actions[torch.from_numpy(a_rows)])


def test_a_chunk_is_the_batches_drawn_one_by_one():
    one, chunked = dm_for("gcbc", batches_per_epoch=7), dm_for("gcbc", batches_per_epoch=7, steps_per_call=3)
    batches, chunks = list(one.train_dataloader()), list(chunked.train_dataloader())
    assert [len(c) for c in chunks] == [3, 3, 1] and len(chunked.train_dataloader()) == 3
    flat = [b for c in chunks for b in c]
    assert all(torch.equal(a[k], b[k]) for a, b in zip(batches, flat, strict=True) for k in a)


def test_bad_input_is_a_user_error():
    with pytest.raises(UserError, match="unknown component"):
        dm_for("vae")
    with pytest.raises(UserError, match="long enough"):
        KitchenDataModule(synthetic(10, 8), "gcbc", batch_size=4, seed=0)  # H_max 20 > 8 steps
    with pytest.raises(UserError, match="no trajectories"):
        KitchenDataModule([], "bc", batch_size=4, seed=0)
