"""Which registered model and version a user's words name, with a one-line error for each miss.

``gcbc`` and ``lit-switch-gcbc`` name the same registered model; a version is written
``gcbc/3``, ``gcbc@pretrained`` or ``models:/lit-switch-gcbc/3`` (``parse_spec``).
"""

from __future__ import annotations

from omegaconf import DictConfig

from lit_switch.errors import UserError
from lit_switch.registry.log import registered_name
from lit_switch.registry.store import client

MODELS_SCHEME = "models:/"
LIST_HINT = "see `lit-switch models list`"


def full_name(cfg: DictConfig, name: str) -> str:
    """``gcbc`` -> ``lit-switch-gcbc``; a name that already has the prefix is kept."""
    return name if name.startswith(str(cfg.registry.prefix)) else registered_name(cfg, name)


def registered_model(cfg: DictConfig, name: str):
    """The ``RegisteredModel`` that ``name`` names (UserError listing the registered ones if none)."""
    from mlflow.exceptions import MlflowException

    full = full_name(cfg, name)
    c = client(cfg)
    try:
        return c.get_registered_model(full)
    except MlflowException:
        prefix = str(cfg.registry.prefix)
        names = sorted(rm.name[len(prefix):] for rm in c.search_registered_models(filter_string=f"name LIKE '{prefix}%'"))
        have = f"registered: {', '.join(names)}" if names else "nothing is registered: run `lit-switch pretrain`"
        raise UserError(f"no registered model {full} ({have}): {LIST_HINT}") from None


def model_version(cfg: DictConfig, name: str, version: str | int | None = None, alias: str | None = None):
    """The ``ModelVersion`` of ``name`` at ``version`` or ``alias`` (UserError naming what exists)."""
    from mlflow.exceptions import MlflowException

    rm = registered_model(cfg, name)
    c = client(cfg)
    if alias is not None:
        have = dict(rm.aliases or {})
        if alias not in have:
            known = ", ".join(f"@{a}" for a in sorted(have)) or "none"
            raise UserError(f"{rm.name} has no alias @{alias} (aliases: {known}): {LIST_HINT}")
        version = have[alias]
    if not str(version).isdigit():
        raise UserError(f"version {version!r} of {rm.name} is not a number: give e.g. {rm.name}/1")
    try:
        return c.get_model_version(rm.name, str(int(version)))
    except MlflowException:
        versions = sorted(int(mv.version) for mv in c.search_model_versions(f"name='{rm.name}'"))
        raise UserError(f"{rm.name} has no version {int(version)} (versions: "
                        f"{', '.join(map(str, versions)) or 'none'}): {LIST_HINT}") from None


def parse_spec(spec: str) -> tuple[str, str | None, str | None]:
    """``name@alias`` -> (name, None, alias); ``name/version`` -> (name, version, None)."""
    s = spec[len(MODELS_SCHEME):] if spec.startswith(MODELS_SCHEME) else spec
    if "@" in s:
        name, _, alias = s.partition("@")
        if name and alias:
            return name, None, alias
    elif "/" in s:
        name, _, version = s.rpartition("/")
        if name and version:
            return name, version, None
    raise UserError(f"cannot read {spec!r} as a model: write NAME@ALIAS (gcbc@pretrained) or NAME/VERSION (gcbc/3)")


def version_of_spec(cfg: DictConfig, spec: str):
    """The ``ModelVersion`` a ``parse_spec`` string names."""
    name, version, alias = parse_spec(spec)
    return model_version(cfg, name, version=version, alias=alias)


def aliases_of(rm, version: str | int) -> list[str]:
    """The aliases of registered model ``rm`` that name ``version``, sorted."""
    return sorted(a for a, v in (rm.aliases or {}).items() if str(v) == str(version))
