"""``lit-switch models pull``: a self-contained copy of one registered version in a folder.

    DIR/
      model.json      component, name, version, aliases, tags, source run (plain JSON)
      weights.pt      the weights-only form (registry/weights.py): torch.load(weights_only=True)
      mlflow_model/   the MLflow pytorch-flavour model (MLmodel, pickled module, requirements)

``load_pulled(DIR)`` rebuilds the module from ``weights.pt`` with the installed code, without
the store and without unpickling anything; ``mlflow.pytorch.load_model("DIR/mlflow_model")``
loads the pickle (trusted input only). The folder is written under a temporary name beside
``DIR`` and renamed at the end, so an interrupted or failed pull leaves no ``DIR`` behind.
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import tempfile
from pathlib import Path

import torch
from omegaconf import DictConfig

from lit_switch.errors import UserError
from lit_switch.registry.lookup import aliases_of, registered_model, version_of_spec
from lit_switch.registry.weights import WEIGHTS_FILE, from_weights, read_weights, save_weights

INFO_FILE = "model.json"
MLFLOW_DIR = "mlflow_model"
WRITE_ERRORS = {errno.ENOSPC, errno.EDQUOT, errno.EACCES, errno.EPERM, errno.EROFS}


def _target(dst: str | Path) -> Path:
    """``dst`` as an absolute path that is missing or an empty folder (UserError otherwise)."""
    dst = Path(dst).expanduser().absolute()
    if dst.exists() and (not dst.is_dir() or any(dst.iterdir())):
        raise UserError(f"{dst} already exists and is not an empty folder: remove it or pick another --to")
    return dst


def pull_to_folder(cfg: DictConfig, spec: str, dst: str | Path) -> dict:
    """Write the version ``spec`` names (``gcbc@pretrained``, ``gcbc/3``) to folder ``dst``; return model.json."""
    import mlflow.artifacts
    import mlflow.pytorch

    mv = version_of_spec(cfg, spec)
    dst = _target(dst)
    rm = registered_model(cfg, mv.name)
    info = {"component": mv.tags.get("component", mv.name[len(str(cfg.registry.prefix)):]),
            "name": mv.name, "version": int(mv.version), "aliases": aliases_of(rm, mv.version),
            "tags": dict(mv.tags), "run_id": mv.run_id, "uri": f"models:/{mv.name}/{mv.version}",
            "files": {"weights": WEIGHTS_FILE, "mlflow_model": MLFLOW_DIR}}
    try:
        dst.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{dst.name}.", suffix=".partial", dir=dst.parent))
    except OSError as e:
        raise UserError(f"cannot write to {dst.parent} ({e.strerror}): pick a writable --to") from None
    try:
        mlflow.artifacts.download_artifacts(artifact_uri=info["uri"], dst_path=str(tmp / MLFLOW_DIR))
        module = mlflow.pytorch.load_model(str(tmp / MLFLOW_DIR), map_location="cpu")  # the store is trusted here
        weights = save_weights(module, tmp / WEIGHTS_FILE)
        info["component"] = weights["component"]
        (tmp / INFO_FILE).write_text(json.dumps(info, indent=2, sort_keys=True) + "\n")
        if dst.exists():
            dst.rmdir()  # empty (checked above)
        os.replace(tmp, dst)
    except OSError as e:
        shutil.rmtree(tmp, ignore_errors=True)
        if e.errno not in WRITE_ERRORS:
            raise
        raise UserError(f"cannot write {dst} ({e.strerror}): free some space or pick a writable --to") from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return info


def is_pulled(path: str | Path) -> bool:
    """Whether ``path`` is a pulled folder (holds weights.pt) or a weights.pt file."""
    p = Path(path).expanduser()
    return (p / WEIGHTS_FILE).is_file() or (p.is_file() and p.name == WEIGHTS_FILE)


def require_pulled(path: str | Path) -> None:
    """UserError unless ``path`` is a pulled folder (or its weights.pt)."""
    if not is_pulled(path):
        raise UserError(f"{path} is not a folder written by `lit-switch models pull` (no {WEIGHTS_FILE}): "
                        "pull one with `lit-switch models pull gcbc@pretrained --to DIR`")


def pulled_info(path: str | Path) -> dict:
    """The model.json of a pulled folder ({} where there is none)."""
    p = Path(path).expanduser()
    folder = p.parent if p.is_file() else p
    try:
        return json.loads((folder / INFO_FILE).read_text())
    except (OSError, ValueError):
        return {}


def load_pulled(path: str | Path, component: str | None = None, freeze: bool = True) -> torch.nn.Module:
    """The module of a pulled folder (or its weights.pt), rebuilt from the weights-only form.

    ``component`` (e.g. ``"gcbc"``): refuse a folder holding another component, on one line.
    """
    p = Path(path).expanduser()
    require_pulled(p)
    weights = read_weights(p if p.is_file() else p / WEIGHTS_FILE)
    got = weights.get("component") if isinstance(weights, dict) else None
    if component is not None and got != component:
        info = pulled_info(p)
        what = f"{info['name']} version {info['version']}" if {"name", "version"} <= set(info) else "its weights"
        raise UserError(f"{path} holds a {got} ({what}), not a {component}: pull a {component} version "
                        f"(`lit-switch models pull {component}@ALIAS --to DIR`)")
    return from_weights(weights, freeze=freeze)
