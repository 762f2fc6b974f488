"""``lit-switch data generate``: the config -> ``data.generation.generate_dataset``."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from lit_switch.config import project_root
from lit_switch.data.generation import dataset_spec, expert_version, generate_dataset


def output_dir(cfg: DictConfig) -> Path:
    """``out`` (relative paths from the cwd), else <project root>/${paths.data}/<preset>."""
    if cfg.out is not None:
        return Path(str(cfg.out)).expanduser().resolve()
    return (project_root() / str(cfg.paths.data) / str(cfg.preset)).resolve()


def workers(cfg: DictConfig) -> int:
    """``workers`` (0 = all cores)."""
    n = int(cfg.workers)
    return n if n > 0 else (os.cpu_count() or 1)


def style_of(cfg: DictConfig, stream: str) -> dict:
    """The expert's style (``kitchen.expert.style.Style``) for ``play`` or ``targets``, as a dict."""
    from lit_switch.kitchen.expert.style import Style

    d = cfg.data
    return Style(noise=float(d[stream].noise), labels=str(d[stream].labels), grasp=str(d.expert.grasp),
                 push=str(d.expert.push), world=str(d.world), world_version=world_version(cfg)).to_dict()


def world_version(cfg: DictConfig) -> int | None:
    """``data.world_version`` (null: the named world's current version)."""
    v = cfg.data.world_version
    return None if v is None else int(v)


def generate(cfg: DictConfig, recorder=None) -> Path:
    """Generate the dataset of ``cfg`` (play, subtask_local, ideal-*, targets-*); return its folder."""
    from lit_switch.data.worlds import world_block, world_params

    d = cfg.data
    spec = dataset_spec(seed=int(cfg.seed), play_demos=int(d.play.demos), sets=int(d.play.sets),
                        max_steps=int(d.play.max_steps), target_demos=int(d.targets.demos),
                        chains=list(OmegaConf.to_container(d.play.chains)),
                        arm_std=float(cfg.kitchen.reset.arm_std),
                        play_style=style_of(cfg, "play"), target_style=style_of(cfg, "targets"),
                        crop={"windows": str(d.crop.windows), "coverage": float(d.crop.coverage),
                              "lead": int(d.crop.lead)},
                        expert=expert_version() if recorder is None else getattr(recorder, "__name__", "custom"))
    world = str(d.world)
    version, params = world_params(world, world_version(cfg))
    if params is not None:  # the demonstrator's parameters fix the arrays: part of the dataset fingerprint
        spec["world"] = {"name": world, "version": version, "params": params}
    protocol = {"test_seed": int(cfg.test_seed),
                "heldout": {k: int(cfg.paper.heldout[k]) for k in ("count", "test_seed", "dev_seed")}}
    out, made = generate_dataset(output_dir(cfg), spec, workers=workers(cfg), preset=str(cfg.preset),
                                 recorder=recorder, world=world_block(world, spec, protocol, version))
    if made:
        print(f"wrote {out} (MINARI_DATASETS_PATH={out}; `lit-switch data stats {out}`)")
    else:
        print(f"{out} already holds the dataset of this config: nothing to do", file=sys.stderr)
    return out


def recrop(src: str, cfg: DictConfig) -> Path:
    """``lit-switch data recrop SRC out=DIR``: SRC's demos cut with ``data.crop``; return the folder."""
    from lit_switch.data.recrop import recrop_dataset
    from lit_switch.errors import UserError

    if cfg.out is None:
        raise UserError("data recrop needs out=DIR (a new folder for the recropped dataset)")
    d = cfg.data.crop
    out, made = recrop_dataset(Path(src).expanduser(), output_dir(cfg),
                               {"windows": str(d.windows), "coverage": float(d.coverage), "lead": int(d.lead)})
    print(f"wrote {out} (`lit-switch data stats {out}`)" if made else f"{out} already holds that dataset: nothing to do")
    return out
