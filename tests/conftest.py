"""Shared fixtures: an isolated MLflow store per test and small configs.

- ``mlflow_template`` (session): a created and migrated SQLite DB, made once (2 s).
- ``mlflow_store``: ``<tmp>/mlruns/mlflow.db`` copied from the template (0.03 s), pointed to by
  ``MLFLOW_TRACKING_URI``, with the working directory changed to ``<tmp>`` (MLflow writes some
  artifacts relative to the cwd); returns the ``<tmp>/mlruns`` folder. Artifacts and
  checkpoints land beside the DB (``lit_switch.registry.store.local_dir``).
- ``smoke_cfg(*overrides)``: the resolved ``preset=smoke`` config with the progress bar off.
- ``fake_dataset`` (session): a small generated-format dataset made with ``fake_recorder``.
- ``registered``: gcbc, distance and bc @pretrained in ``mlflow_store`` (2 steps each, a few
  seconds): enough to fine-tune gcbc and to evaluate the replay, bc and gcbc agents.
- ``tracking_server``: (url, folder) of a fresh local ``mlflow server`` (SQLite backend and
  proxied artifacts in tmp, a free port), a team's shared server; stopped after the test.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace

import pytest
from omegaconf import DictConfig

DB = "mlflow.db"


def pytest_configure(config: pytest.Config) -> None:
    """The Lightning warnings ``stages/trainer.py`` silences (pytest resets filters set at import)."""
    from lit_switch.stages.trainer import QUIET_WARNINGS

    for message in QUIET_WARNINGS:
        config.addinivalue_line("filterwarnings", f"ignore:{message}")


@pytest.fixture(autouse=True)
def _mlflow_uris():
    """The store URIs as they were, after each test and after its monkeypatch has been undone.

    ``mlflow.set_tracking_uri`` / ``set_registry_uri`` write ``MLFLOW_TRACKING_URI`` /
    ``MLFLOW_REGISTRY_URI`` into ``os.environ`` behind monkeypatch's back, so a monkeypatch undo
    can "restore" an earlier test's value; left there, the next test (or the fit processes it
    spawns) talks to a deleted temporary store. Set up before ``monkeypatch``, torn down after it.
    """
    keys = ("MLFLOW_TRACKING_URI", "MLFLOW_REGISTRY_URI")
    before = {k: os.environ.get(k) for k in keys}
    yield
    for k, v in before.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


@pytest.fixture(autouse=True)
def _quiet_mlflow(_mlflow_uris, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MLFLOW_DISABLE_TELEMETRY", "true")
    monkeypatch.setenv("MLFLOW_ENABLE_ARTIFACTS_PROGRESS_BAR", "false")


@pytest.fixture(scope="session")
def mlflow_template(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh, migrated MLflow SQLite DB to copy from (creating one costs about 2 s)."""
    from mlflow.tracking import MlflowClient

    folder = tmp_path_factory.mktemp("mlflow-template")
    db = folder / DB
    cwd = os.getcwd()
    os.chdir(folder)  # the "Default" experiment's artifact root is ./mlruns of the creator
    try:
        MlflowClient(f"sqlite:///{db}").search_experiments(max_results=1)
    finally:
        os.chdir(cwd)
    return db


@pytest.fixture
def one_thread():
    """One intra-op thread: on a busy 2-core machine two threads ran the small nets 10-40x slower."""
    import torch

    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)


@pytest.fixture
def mlflow_store(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, mlflow_template: Path) -> Path:
    """An empty MLflow store of this test only: ``<tmp>/mlruns`` (cwd = ``<tmp>``)."""
    import mlflow

    store = tmp_path / "mlruns"
    store.mkdir()
    shutil.copy(mlflow_template, store / DB)
    uri = f"sqlite:///{store / DB}"
    monkeypatch.setenv("MLFLOW_TRACKING_URI", uri)
    monkeypatch.setenv("MLFLOW_REGISTRY_URI", uri)
    monkeypatch.chdir(tmp_path)
    mlflow.set_tracking_uri(uri)
    mlflow.set_registry_uri(uri)
    return store


@pytest.fixture
def smoke_cfg() -> Callable[..., DictConfig]:
    """``smoke_cfg("gcbc.max_steps=5", ...)``: the smoke preset plus overrides, progress bar off."""
    from lit_switch.config import load_config

    def make(*overrides: str) -> DictConfig:
        # workers=1: components one after another in the test process (tests/test_parallel_fit.py
        # checks that the side-by-side fit gives the same weights)
        return load_config(["preset=smoke", "trainer.progress_bar=false", "workers=1", *overrides])

    return make


def fake_recorder(tasks, seed, *, max_steps=320, arm_std=0.0, style=None):
    """A stand-in for ``kitchen.expert.record_episode`` (no MuJoCo): subtask k rewarded at step
    25 + 40 k + seed % 5; smooth random-walk states and actions, every episode a success."""
    import numpy as np

    from lit_switch.kitchen.tasks import SUBTASKS

    rng = np.random.default_rng(seed)
    T = max_steps
    comp = np.zeros((T, len(SUBTASKS)), dtype=bool)
    steps = {}
    for k, t in enumerate(tasks):
        steps[t] = 25 + 40 * k + seed % 5
        comp[steps[t], SUBTASKS.index(t)] = True
    obs = np.cumsum(rng.normal(scale=0.02, size=(T + 1, 59)), axis=0).astype(np.float32)
    return SimpleNamespace(
        observations=obs, actions=np.tanh(rng.normal(size=(T, 9))).astype(np.float32),
        rewards=comp.sum(1).astype(np.float32), completions=comp, object_state=obs[:, 18:39].copy(),
        tasks=tuple(tasks), seed=seed, reward_steps=steps, success=True, held=False, length=T)


def load_script(name: str):
    """The module of ``scripts/<name>.py`` (scripts are not a package), freshly executed."""
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "scripts" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="session")
def fake_dataset(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A generated-format dataset folder (manifest, Minari splits, npz cache) from ``fake_recorder``:
    12 play demos over 6 sets, 2 target demos per task, 200 steps; about a second to make.
    Pass it as ``out=<folder>`` to ``pretrain`` (an existing dataset is used as it is)."""
    from lit_switch.data.generation import dataset_spec, generate_dataset

    spec = dataset_spec(seed=0, play_demos=12, sets=6, max_steps=200, target_demos=2)
    out, _ = generate_dataset(tmp_path_factory.mktemp("data") / "fake", spec, workers=1,
                              preset="fake", recorder=fake_recorder)
    return out


TINY_FINETUNE = ("finetune.skill_vae.epochs=2", "finetune.distance.epochs=2", "finetune.gcbc.max_steps=5",
                 "finetune.bc.max_steps=5", "seeds=2", "evaluate.max_steps=12", "evaluate.workers=1")


@pytest.fixture
def pretrained(mlflow_store, smoke_cfg, fake_dataset):
    """Smoke models pretrained on the fake dataset in this test's store; returns ``cfg(*extra)`` for task1
    with tiny fine-tuning and evaluation sizes."""
    from lit_switch.stages.pretrain import pretrain
    from lit_switch.stages.resolve_fits import pretrain_spec

    pretrain(pretrain_spec(smoke_cfg(f"out={fake_dataset}")))

    def cfg(*extra):
        return smoke_cfg(f"out={fake_dataset}", "task=task1", *TINY_FINETUNE, *extra)

    return cfg


@pytest.fixture
def registered(mlflow_store: Path, smoke_cfg, fake_dataset: Path) -> DictConfig:
    """gcbc, distance and bc @pretrained, 2 steps each; returns the config that made them."""
    from lit_switch.stages.pretrain import pretrain
    from lit_switch.stages.resolve_fits import pretrain_spec

    cfg = smoke_cfg(f"out={fake_dataset}", "components=[gcbc,distance,bc]", "gcbc.max_steps=2",
                    "distance.max_steps=2", "bc.max_steps=2")
    pretrain(pretrain_spec(cfg))
    return cfg


@pytest.fixture
def tracking_server(tmp_path: Path):
    """``(http://127.0.0.1:<port>, folder)`` of a fresh ``mlflow server``; stopped (its process group) after the test."""
    from lit_switch.registry.ui import free_port, server_command, start, stop

    root = tmp_path / "server"
    root.mkdir()
    proc, url = start(server_command(root, free_port(), artifacts="proxy"), root / "server.log")
    try:
        yield url, root
    finally:
        stop(proc)


@pytest.fixture(autouse=True)
def _denormals_back_to_default():
    """A pipeline run in-process sets trainer.flush_denormal for the whole process (set_threads):
    every test starts again from torch's default, so none depends on the order they ran in."""
    yield
    import torch

    torch.set_flush_denormal(False)
