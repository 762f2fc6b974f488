"""Shared fixtures: an isolated MLflow store per test and small configs.

- ``mlflow_template`` (session): a created and migrated SQLite DB, made once (2 s).
- ``mlflow_store``: ``<tmp>/mlruns/mlflow.db`` copied from the template (0.03 s), pointed to by
  ``MLFLOW_TRACKING_URI``, with the working directory changed to ``<tmp>`` (MLflow writes some
  artifacts relative to the cwd); returns the ``<tmp>/mlruns`` folder. Artifacts and
  checkpoints land beside the DB (``lit_switch.registry.store.local_dir``).
- ``smoke_cfg(*overrides)``: the resolved ``preset=smoke`` config with the progress bar off.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest
from omegaconf import DictConfig

DB = "mlflow.db"


@pytest.fixture(autouse=True)
def _quiet_mlflow(monkeypatch: pytest.MonkeyPatch) -> None:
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
def mlflow_store(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, mlflow_template: Path) -> Path:
    """An empty MLflow store of this test only: ``<tmp>/mlruns`` (cwd = ``<tmp>``)."""
    import mlflow

    store = tmp_path / "mlruns"
    store.mkdir()
    shutil.copy(mlflow_template, store / DB)
    uri = f"sqlite:///{store / DB}"
    monkeypatch.setenv("MLFLOW_TRACKING_URI", uri)
    monkeypatch.delenv("MLFLOW_REGISTRY_URI", raising=False)
    monkeypatch.chdir(tmp_path)
    mlflow.set_tracking_uri(uri)
    mlflow.set_registry_uri(uri)
    return store


@pytest.fixture
def smoke_cfg() -> Callable[..., DictConfig]:
    """``smoke_cfg("gcbc.max_steps=5", ...)``: the smoke preset plus overrides, progress bar off."""
    from lit_switch.config import load_config

    def make(*overrides: str) -> DictConfig:
        return load_config(["preset=smoke", "trainer.progress_bar=false", *overrides])

    return make
