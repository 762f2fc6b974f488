"""Move an alias to a version (``lit-switch models promote gcbc 3 pretrained``).

Every later load of ``@alias`` (agents, fine-tuning's source, ``models pull``) gets that version;
the version it named before keeps its files and tags and is still reachable by number.
"""

from __future__ import annotations

from omegaconf import DictConfig

from lit_switch.errors import UserError
from lit_switch.registry.lookup import model_version, registered_model
from lit_switch.registry.store import client


def promote(cfg: DictConfig, name: str, version: str | int, alias: str) -> dict:
    """Point ``alias`` of ``name`` at ``version``; return {name, version, alias, previous}."""
    from mlflow.exceptions import MlflowException

    if not alias or any(ch in alias for ch in "@/ "):
        raise UserError(f"bad alias {alias!r}: use letters, digits, '-' and '_' (e.g. pretrained)")
    mv = model_version(cfg, name, version=version)
    previous = (registered_model(cfg, name).aliases or {}).get(alias)
    try:
        client(cfg).set_registered_model_alias(mv.name, alias, mv.version)
    except MlflowException as e:
        msg = str(e).strip().splitlines()[0]
        raise UserError(f"cannot set @{alias} on {mv.name} ({msg}): pick another alias") from None
    return {"name": mv.name, "version": int(mv.version), "alias": alias,
            "previous": None if previous is None else int(previous)}
