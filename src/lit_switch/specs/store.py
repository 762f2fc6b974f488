"""Where the MLflow store lives (``registry.store``)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Store:
    """``mlruns``: ``paths.mlruns`` (relative to the project root unless absolute); the
    ``MLFLOW_TRACKING_URI`` / ``MLFLOW_REGISTRY_URI`` environment still overrides it."""

    mlruns: str
