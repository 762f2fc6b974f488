"""``lit-switch data generate``: the config -> ``data.generation.generate_dataset``."""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from lit_switch.stages.inputs import write_dataset
from lit_switch.stages.resolve import dataset_of, output_dir


def generate(cfg: DictConfig, recorder=None) -> Path:
    """Generate the dataset of ``cfg`` (play, subtask_local, ideal-*, targets-*); return its folder."""
    return write_dataset(dataset_of(cfg, recorder=recorder), recorder)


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
