"""Config merging: base YAMLs + preset + command-line dotlist, OmegaConf struct mode.

Every ``configs/*.yaml`` and ``configs/components/*.yaml`` holds its own top-level keys; they
are merged, then ``configs/presets/<preset>.yaml`` (``preset=`` or its alias ``experiment=``),
then the dotlist. Struct mode is on after the base merge, so an unknown key is an error.
"""

from __future__ import annotations

import os
from pathlib import Path

from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from lit_switch.errors import UserError

PRESET_ALIASES = ("preset", "experiment")


def project_root() -> Path:
    """The repository root (holds configs/); ``LIT_SWITCH_ROOT`` overrides."""
    env = os.environ.get("LIT_SWITCH_ROOT")
    if env:
        return Path(env).resolve()
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / "configs" / "base.yaml").exists():
            return parent
    return Path.cwd()


def config_dir() -> Path:
    d = project_root() / "configs"
    if not (d / "base.yaml").exists():
        raise UserError(f"no configs/base.yaml under {d.parent}: run from the project root or set LIT_SWITCH_ROOT")
    return d


def presets() -> list[str]:
    return sorted(p.stem for p in (config_dir() / "presets").glob("*.yaml"))


def _split_preset(overrides: list[str]) -> tuple[str | None, list[str]]:
    preset, rest = None, []
    for o in overrides:
        key, sep, value = o.partition("=")
        if sep and key.strip() in PRESET_ALIASES:
            preset = value.strip()
        else:
            rest.append(o)
    return preset, rest


def load_config(overrides: list[str] | tuple[str, ...] = ()) -> DictConfig:
    """Merge base, preset and dotlist overrides into one struct-mode DictConfig."""
    d = config_dir()
    files = [d / "base.yaml"] + sorted(p for p in d.glob("*.yaml") if p.name != "base.yaml")
    files += sorted((d / "components").glob("*.yaml"))
    cfg = OmegaConf.merge(*[OmegaConf.load(f) for f in files])
    preset, rest = _split_preset(list(overrides))
    preset = preset or cfg.preset
    path = d / "presets" / f"{preset}.yaml"
    if not path.exists():
        raise UserError(f"unknown preset {preset!r}: use one of {', '.join(presets())}")
    OmegaConf.set_struct(cfg, True)
    try:
        cfg = OmegaConf.merge(cfg, OmegaConf.load(path))
        cfg.preset = preset
        for o in rest:
            if "=" not in o:
                raise UserError(f"bad override {o!r}: write key=value (e.g. seed=1)")
        cfg = OmegaConf.merge(cfg, OmegaConf.from_dotlist(rest))
    except OmegaConfBaseException as e:
        msg = str(e).splitlines()[0]
        raise UserError(f"bad config override ({msg}): check the key against configs/ or `lit-switch config`") from None
    return cfg


def to_container(cfg: DictConfig) -> dict:
    """A resolved plain dict (what is logged and saved with models)."""
    return OmegaConf.to_container(cfg, resolve=True)
