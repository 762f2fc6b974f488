"""The fine-tuning's and the pretraining's specs: their checks, then what they read.

The fits themselves (component sections, trainer, registry) read ``FitSpec.config``, the resolved
config that every run logs and every version saves.
"""

from __future__ import annotations

from omegaconf import DictConfig, OmegaConf

from lit_switch.errors import UserError
from lit_switch.kitchen.tasks import TARGET_TASKS, resolve_task
from lit_switch.registry.aliases import finetuned_alias, pretrained_alias, source_alias
from lit_switch.specs.stages import FinetuneSpec, FitSpec, PretrainSpec
from lit_switch.stages.finetune import (
    DEMO_ONLY,
    FINETUNABLE,
    anchor,
    demo_noise,
    ema_decay,
    skill_demo_share,
)
from lit_switch.stages.resolve import (
    dataset_of,
    demo_count,
    evaluation_of,
    inputs_of,
    store_of,
    threads_of,
)

DATASETS = ("subtask_local", "ideal")


def finetune_spec(cfg: DictConfig) -> FinetuneSpec:
    """``lit-switch finetune``'s spec: typos, a bad demo_share, ema decay, L2-SP weight or demo noise and (with
    ``finetune.evaluate``) bad agents or settings fail before data is read, demos recorded or the store touched."""
    comps = [str(c) for c in cfg.finetune.components]
    bad = [c for c in comps if c not in FINETUNABLE]
    if bad:
        raise UserError(f"unknown component(s) {bad} in finetune.components: use {', '.join(FINETUNABLE)}")
    for comp in set(comps) & set(DEMO_ONLY):
        skill_demo_share(cfg, comp)
    for comp in comps:
        ema_decay(cfg.finetune[comp], comp)
        anchor(comp, cfg.finetune[comp])
        demo_noise(comp, cfg.finetune[comp])
    evaluation = evaluation_of(cfg) if cfg.finetune.evaluate else None
    name, _ = resolve_task(cfg.task)
    demo_count(cfg)
    return FinetuneSpec(threads=threads_of(cfg), store=store_of(cfg), inputs=inputs_of(cfg), evaluation=evaluation,
                        fit=FitSpec(cfg), components=tuple(comps), source=source_alias(cfg, name),
                        alias=finetuned_alias(cfg, name), experiment=str(cfg.finetune.experiment))


def check_pretrain(cfg: DictConfig) -> list[str]:
    """The components to train, after checking names, dataset and task (UserError otherwise)."""
    import lit_switch.components as comps

    known = tuple(comps.COMPONENTS)
    names = [str(c) for c in cfg.components]
    bad = [c for c in names if c not in known]
    if bad or not names:
        raise UserError(f"unknown component(s) {bad or names}: components=[...] takes {', '.join(known)}")
    if cfg.dataset not in DATASETS:
        raise UserError(f"unknown dataset {cfg.dataset!r}: use dataset=subtask_local or dataset=ideal task=task1")
    if cfg.dataset == "ideal" and cfg.task not in TARGET_TASKS:
        raise UserError(f"dataset=ideal needs task= one of {', '.join(TARGET_TASKS)} (got {cfg.task})")
    return names


def pretrain_spec(cfg: DictConfig) -> PretrainSpec:
    """``lit-switch pretrain``'s spec: the preset's and dataset's own alias goes into the fits'
    ``registry.alias``, so a smoke or ideal run never moves @pretrained."""
    names = check_pretrain(cfg)
    alias = pretrained_alias(cfg)
    fit = OmegaConf.merge(cfg, {"registry": {"alias": alias}})
    return PretrainSpec(threads=threads_of(cfg), store=store_of(cfg), dataset=dataset_of(fit), fit=FitSpec(fit),
                        components=tuple(names), alias=alias)
