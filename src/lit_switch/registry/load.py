"""Load a registered component by name and alias, or pull its files.

``load_component("gcbc")`` is ``mlflow.pytorch.load_model("models:/lit-switch-gcbc@pretrained")``
on this project's store: the pickled LightningModule with its methods (``act``, ``encode``, ...)
and normalisation buffers, on the CPU, in eval mode, its parameters frozen (style note 7). The
default alias is the config's pretrained alias (``pretrained``; ``pretrained-smoke`` for
preset=smoke: ``registry/aliases.py``). A folder written by ``lit-switch models pull`` loads
from its weights-only form instead (``registry/pull.py``): no store, nothing unpickled.
Unpickling a registered version runs code named by the pickle: load from trusted stores only.
"""

from __future__ import annotations

from pathlib import Path

import torch
from omegaconf import DictConfig

from lit_switch.errors import UserError
from lit_switch.registry.aliases import pretrained_alias
from lit_switch.registry.lookup import full_name
from lit_switch.registry.store import ensure_store
from lit_switch.specs.store import Store


def model_uri(name_or_uri: str, alias: str, cfg: DictConfig) -> str:
    """``models:/...`` and ``runs:/...`` URIs pass through; a component or registered name gets ``@alias``."""
    if ":/" in name_or_uri:
        return name_or_uri
    return f"models:/{full_name(cfg, name_or_uri)}@{alias}"


def _config(cfg: DictConfig | None) -> DictConfig:
    if cfg is not None:
        return cfg
    from lit_switch.config import load_config

    return load_config()


def load_component(name_or_uri: str, alias: str | None = None, cfg: DictConfig | None = None,
                   freeze: bool = True) -> torch.nn.Module:
    """The registered module ``name_or_uri`` (``"gcbc"``, ``"models:/lit-switch-gcbc/3"``, or a pulled folder)."""
    from lit_switch.registry.pull import is_pulled, load_pulled

    if ":/" not in name_or_uri and is_pulled(name_or_uri):
        return load_pulled(name_or_uri, freeze=freeze)
    cfg = _config(cfg)
    return load_version(model_uri(name_or_uri, alias or pretrained_alias(cfg), cfg), cfg, freeze)


def load_version(uri: str, store: Store | DictConfig, freeze: bool = True) -> torch.nn.Module:
    """The module at ``uri`` (``models:/<name>/<version>``, ``models:/<name>@<alias>``) of ``store``, on the CPU, in eval mode."""
    import mlflow.pytorch
    from mlflow.exceptions import MlflowException

    ensure_store(store)
    try:
        model = mlflow.pytorch.load_model(uri, map_location="cpu")
    except MlflowException as e:
        msg = str(e).splitlines()[0]
        raise UserError(f"cannot load {uri} ({msg}): run `lit-switch pretrain` or see `lit-switch models list`") from None
    model.eval()
    if freeze:
        for p in model.parameters():
            p.requires_grad_(False)
    return model


def pull(name_or_uri: str, dst: str | Path, alias: str | None = None,
         cfg: DictConfig | None = None) -> Path:
    """Download a registered version's MLflow files (MLmodel, pickled model, requirements) to ``dst``.

    ``lit-switch models pull`` (``registry/pull.py``) adds the weights-only form and model.json.
    """
    import mlflow.artifacts

    cfg = _config(cfg)
    ensure_store(cfg)
    uri = model_uri(name_or_uri, alias or pretrained_alias(cfg), cfg)
    Path(dst).mkdir(parents=True, exist_ok=True)
    return Path(mlflow.artifacts.download_artifacts(artifact_uri=uri, dst_path=str(dst)))
