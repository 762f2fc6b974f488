"""Components fitted side by side (stages/parallel_fit.py): the plan, and the same weights as in sequence."""

from __future__ import annotations

import mlflow
import torch

from lit_switch.registry.load import load_component
from lit_switch.stages.parallel_fit import plan_groups
from lit_switch.stages.pretrain import pretrain
from lit_switch.stages.resolve_fits import pretrain_spec

NAMES = ["skill_vae", "distance", "gcbc", "bc", "classifier"]


def test_plan_puts_the_long_fit_alone_and_keeps_the_order(smoke_cfg):
    cfg = smoke_cfg("workers=2", "skill_vae.max_steps=8000", "gcbc.max_steps=20000", "bc.max_steps=10000",
                    "classifier.max_steps=15000", "distance.max_steps=4000")
    # longest first onto the least loaded: skill_vae 384k, gcbc 160k, classifier 135k, distance 92k, bc 90k ms
    assert plan_groups(cfg, NAMES) == [["skill_vae", "bc"], ["distance", "gcbc", "classifier"]]
    assert plan_groups(smoke_cfg("workers=1"), NAMES) == [NAMES]
    assert plan_groups(smoke_cfg("workers=2"), ["gcbc"]) == [["gcbc"]]
    assert plan_groups(smoke_cfg("workers=2", "trainer.devices=2", "trainer.strategy=ddp"), NAMES) == [NAMES]
    three = plan_groups(smoke_cfg("workers=3"), NAMES)
    assert sorted(n for g in three for n in g) == sorted(NAMES) and len(three) == 3


def _weights(cfg) -> dict[str, dict[str, torch.Tensor]]:
    return {n: {k: v.clone() for k, v in load_component(n, cfg=cfg).state_dict().items()} for n in NAMES}


def test_side_by_side_fit_gives_the_sequential_weights(tmp_path, mlflow_template, smoke_cfg, fake_dataset,
                                                       monkeypatch):
    import shutil

    got = {}
    for workers in (1, 2):
        store = tmp_path / f"store{workers}"
        store.mkdir()
        shutil.copy(mlflow_template, store / "mlflow.db")
        uri = f"sqlite:///{store / 'mlflow.db'}"
        monkeypatch.setenv("MLFLOW_TRACKING_URI", uri)
        monkeypatch.setenv("MLFLOW_REGISTRY_URI", uri)  # both: mlflow.set_registry_uri of the first store sets it
        monkeypatch.chdir(store)
        mlflow.set_tracking_uri(uri)
        mlflow.set_registry_uri(uri)
        cfg = smoke_cfg(f"out={fake_dataset}", f"workers={workers}")
        res = pretrain(pretrain_spec(cfg))
        assert [r["component"] for r in res] == NAMES and all(r["version"] == 1 for r in res), (workers, res)
        got[workers] = _weights(cfg)
    for n in NAMES:
        a, b = got[1][n], got[2][n]
        assert a.keys() == b.keys()
        for k in a:
            assert torch.equal(a[k], b[k]), f"{n}.{k} differs between the sequential and the side-by-side fit"
