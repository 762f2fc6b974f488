"""``lit-switch finetune``: adapt the pretrained components to the target demo(s), then evaluate.

Paper Sec. 4.3 and App. C.2, per component (``finetune.<component>``):
- skill VAE with q_psi: all parameters, the steps of ``epochs`` passes over the demo's skill
  windows (Table 7: 500 epochs), ``demo_share`` of each batch from the demo and the rest offline
  windows (default 0.1, not the paper's; 1.0: the demo's windows only, paper C.2);
- distance: ``epochs`` passes over the demo's anchor/positive pairs (Table 7: 50);
- GCBC, BC (and the classifier if listed): ``max_steps`` steps with ``demo_share`` (2%) of each
  batch from the demo and the rest from the offline data.
An "epoch" over the demo is ceil(windows / batch_size) batches drawn uniformly from its windows.
Each fine-tuned module is a new version of its registered model with alias
``<task>-<N>demo-s<seed>`` and tags naming the source version (``finetuned_from``) and the
demo's fingerprint. The MLflow record is one parent run per fine-tuning in
``finetune.experiment`` with a child run per component; the evaluation callback, attached to
the last fit, logs its result into the parent run. A rerun with the same source versions, demo,
settings and seed reuses what is registered (nothing is trained twice); ``demos=0`` trains
nothing and the agents use the source versions.
"""

from __future__ import annotations

import hashlib
import json
import math
import sys
import time

import lightning as L
from omegaconf import DictConfig, OmegaConf

from lit_switch.components.chunking import steps_per_call
from lit_switch.config import to_container
from lit_switch.data import samplers as S
from lit_switch.data.datamodule import FlatBuffer
from lit_switch.data.targets import demo_fingerprint
from lit_switch.data.trajectory import without_start_pause
from lit_switch.errors import UserError
from lit_switch.evaluation.assemble import aliases, check_view
from lit_switch.evaluation.charts import log_curves
from lit_switch.provenance import code_digest
from lit_switch.registry.load import load_component
from lit_switch.registry.log import log_and_register, registered_name
from lit_switch.registry.store import (
    checkpoints_dir,
    client,
    ensure_store,
    experiment_id,
    mark_failed,
)
from lit_switch.specs.stages import FinetuneSpec
from lit_switch.stages.l2sp import L2SP
from lit_switch.stages.trainer import RegisterOnFitEnd, build_trainer, make_logger, set_threads

DEMO_ONLY = ("skill_vae", "distance")  # epochs over the demo (paper C.2: the demo alone; the skill VAE mixes offline
                                       # windows in below demo_share 1); the rest mix in offline data for max_steps
FINETUNABLE = ("skill_vae", "distance", "gcbc", "bc", "classifier")
ADDED_LATER = {"gcbc": ("lr", "ema", "l2sp", "demo_noise"), "bc": ("lr", "ema", "l2sp", "demo_noise")}  # finetune.<comp> settings added after versions were
                                                            # registered: null stays out of their key


def demo_steps(comp: str, demos, batch_size: int, epochs: int, horizon: int, view: str) -> int:
    """Optimiser steps of ``epochs`` passes over the demo windows (skill VAE) or rows (distance)."""
    buf = FlatBuffer.build(demos, view)
    n = S.window_count(buf.table, horizon) if comp == "skill_vae" else S.window_count(buf.table, 1)
    if n == 0:
        raise UserError(f"the demo is too short for {comp} fine-tuning ({horizon + 1} states needed)")
    return int(epochs) * math.ceil(n / int(batch_size))


def skill_demo_share(cfg: DictConfig, comp: str) -> float:
    """The demo's share of each fine-tuning batch of a DEMO_ONLY component, as configured: the skill
    VAE's ``finetune.skill_vae.demo_share`` (checked to lie in (0, 1]); 1.0 (the demo alone) for
    the distance, which has no such setting."""
    share = float(cfg.finetune[comp].get("demo_share", 1.0))
    if not 0.0 < share <= 1.0:
        raise UserError(f"finetune.{comp}.demo_share={share} is outside (0, 1]: use 1.0 (the demo alone, paper C.2) "
                        "or e.g. 0.5 (half of each batch offline windows)")
    return share


def demo_only(cfg: DictConfig, comp: str) -> bool:
    """Is ``comp`` fine-tuned on the demo alone? The distance always; the skill VAE unless its
    ``finetune.skill_vae.demo_share`` is below 1 (offline windows mixed in)."""
    return comp in DEMO_ONLY and skill_demo_share(cfg, comp) == 1.0


def component_cfg(cfg: DictConfig, comp: str, demos) -> DictConfig:
    """cfg with ``cfg[comp]`` set to the fine-tuning batch size, steps, demo share and validation."""
    sec = cfg.finetune[comp]
    if comp in DEMO_ONLY:
        bs = int(sec.batch_size)
        steps = demo_steps(comp, demos, bs, int(sec.epochs), int(cfg.skill_vae.horizon), str(cfg.data.state_view))
        share = skill_demo_share(cfg, comp)
        share = 0.0 if share == 1.0 else share  # the datamodule's 0: its trajectories are the demo's, nothing mixed in
        over = {"max_steps": steps, "batch_size": bs, "demo_share": share, "val_fraction": 0.0, "val_batches": 0}
    else:
        steps = int(sec.max_steps)
        over = {"max_steps": steps, "demo_share": float(sec.demo_share)}
    over["batches_per_epoch"] = max(1, min(steps, int(cfg[comp].batches_per_epoch)))
    sub = OmegaConf.merge(cfg, {comp: over, "registry": {"experiment": str(cfg.finetune.experiment)}})
    return sub


def finetune_key(cfg: DictConfig, comp: str, source_uri: str, demo_fp: str, data_fp: str) -> str:
    """What makes two fine-tunings the same: source, demo, offline data, every setting of the fit, seed,
    and the code (``provenance.code_digest``: a version older code fine-tuned is not reused)."""
    sub = component_cfg(cfg, comp, None) if comp not in DEMO_ONLY else cfg
    # steps_per_call changes how Lightning groups the steps, not the fit (tests/test_chunked_training.py),
    # so it is left out: versions fine-tuned before it existed stay reusable. The progress bar only
    # draws the terminal: keyed as off, the value paper jobs run with, so that `make paper` reuses a
    # fine-tuning `lit-switch finetune` (`make all`) registered with the bar on, and keeps its own
    trainer = {k: v for k, v in to_container(cfg.trainer).items() if k != "steps_per_call"}
    if cfg.finetune[comp].get("ema") is not None:  # the average is updated once per chunk: the chunk is the fit's
        trainer["steps_per_call"] = steps_per_call(sub, comp)
    trainer["progress_bar"] = False
    blob = {"component": comp, "source": source_uri, "demo": demo_fp, "data": data_fp,
            "finetune": _key_settings(cfg, comp), "section": to_container(sub[comp]),
            "view": str(cfg.data.state_view), "trainer": trainer, "seed": int(cfg.seed),
            "demos": int(cfg.demos), "code": code_digest()}
    return hashlib.sha256(json.dumps(blob, sort_keys=True).encode()).hexdigest()[:12]


def fit_demos(cfg: DictConfig, comp: str, demos: list) -> list:
    """The demos ``comp`` is fitted on: without their leading stand-still steps where
    ``finetune.<comp>.skip_start_pause`` (a single-step policy cannot tell the pause's "wait" from
    the "go" that follows in the same state); the agents' reference demo keeps them."""
    if not cfg.finetune[comp].get("skip_start_pause", False):
        return demos
    return [without_start_pause(d) for d in demos]


def _key_settings(cfg: DictConfig, comp: str) -> dict:
    """``finetune.<comp>`` for the key; a skill ``demo_share`` of 1.0 (the demo alone, the only
    behaviour before the setting existed) is left out so that earlier versions stay reusable,
    and so is ``skip_start_pause``: the key's demo fingerprint is that of the demos fitted; a null
    setting that a component gained later (``ADDED_LATER``) likewise."""
    sec = to_container(cfg.finetune[comp])
    sec.pop("skip_start_pause", None)
    for key in ADDED_LATER.get(comp, ()):  # null: the fit as before the setting existed
        if sec.get(key) is None:
            sec.pop(key, None)
    if demo_only(cfg, comp):
        sec.pop("demo_share", None)
    return sec


def _reusable(cfg: DictConfig, comp: str, alias: str, key: str) -> int | None:
    """The version already fine-tuned with this key under ``alias``, else None."""
    ver = aliases(cfg, registered_name(cfg, comp)).get(alias)
    if ver is None:
        return None
    mv = client(cfg).get_model_version(registered_name(cfg, comp), ver)
    return int(ver) if mv.tags.get("finetune_key") == key else None


def finetune_one(cfg: DictConfig, comp: str, *, offline, demos, alias: str, source_uri: str, tags: dict,
                 parent: str, callbacks=()) -> dict:
    """Fine-tune one component from ``source_uri``; register it under ``alias``; return its record."""
    sub = component_cfg(cfg, comp, demos)
    import lit_switch.components as comps

    L.seed_everything(int(cfg.seed), workers=True, verbose=False)
    module = load_component(source_uri, cfg=cfg, freeze=False)
    check_view(module, source_uri, str(cfg.data.state_view))
    sec = cfg.finetune[comp]
    for key in ("lr", "optimizer"):  # finetune.<comp>.lr / .optimizer: null keeps the pretrained setting
        if sec.get(key) is not None:
            module.hparams[key] = float(sec[key]) if key == "lr" else str(sec[key])
    module.train()
    for p in module.parameters():
        p.requires_grad_(True)
    trajs, mix = (demos, None) if demo_only(cfg, comp) else (offline, demos)
    dm = comps.datamodule_for(comp, sub, trajs, demos=mix, demo_noise=demo_noise(comp, sec))
    tracking = ensure_store(cfg)
    ctags = {**tags, "component": comp, "finetuned_from": source_uri, "mlflow.parentRunId": parent,
             "kind": "finetune-component"}
    logger = make_logger(sub, tracking, None, run_name=f"{comp}-{alias}", tags=ctags)
    run_id = logger.run_id
    c = client(cfg)
    from mlflow.entities import Param

    logged = to_container(sub[comp])  # the fit's section, with what the fine-tuning set on the module
    logged.update({k: module.hparams[k] for k in ("lr", "optimizer") if sec.get(k) is not None})
    if ema_decay(sec, comp) is not None:
        logged["ema"] = ema_decay(sec, comp)
    if anchor(comp, sec):
        logged["l2sp"] = float(sec.l2sp)
    if comp in DEMO_ONLY:  # the setting as given (1.0: the demo alone), not the datamodule's 0 = no mixing
        logged["demo_share"] = skill_demo_share(cfg, comp)
    c.log_batch(run_id, params=[Param(f"ft.{k}", str(v)) for k, v in logged.items()]
                + [Param("ft.source", source_uri), Param("ft.alias", alias), Param("ft.seed", str(cfg.seed))])
    c.log_text(run_id, OmegaConf.to_yaml(sub, resolve=True), "config.yaml")
    reg_cfg = OmegaConf.merge(sub, {"registry": {"alias": alias}})
    reg = RegisterOnFitEnd(lambda m: log_and_register(reg_cfg, m, comp, run_id, ctags))
    ckpt = checkpoints_dir(cfg) / f"finetune-{alias}-{comp}"
    trainer = build_trainer(sub, comp, ckpt, logger, [*anchor(comp, sec), *weight_average(sub, comp, sec), reg, *callbacks])
    t0 = time.perf_counter()
    trainer.fit(module, datamodule=dm)
    evaluated_s = sum(getattr(cb, "fit_end_s", 0.0) for cb in callbacks)  # the evaluation after the last fit
    fit_s = time.perf_counter() - t0 - evaluated_s
    c.log_metric(run_id, "time/fit_s", fit_s)
    log_curves(c, run_id)
    print(f"{comp}: fine-tuned {trainer.global_step} steps in {fit_s:.1f} s from {source_uri}; registered "
          f"{registered_name(cfg, comp)} version {reg.version} @{alias}", file=sys.stderr)
    return {"component": comp, "version": reg.version, "steps": int(trainer.global_step), "fit_s": round(fit_s, 1),
            "run_id": run_id, "finetuned_from": source_uri, "reused": False}


def anchor(comp: str, sec) -> list:
    """``[L2SP(alpha)]`` when ``finetune.<comp>.l2sp`` is set (checked > 0), else []."""
    alpha = sec.get("l2sp")
    if alpha is None:
        return []
    if not float(alpha) > 0.0:
        raise UserError(f"finetune.{comp}.l2sp={alpha}: give a penalty weight > 0, e.g. 0.1, or null for none")
    return [L2SP(float(alpha))]


def demo_noise(comp: str, sec) -> float:
    """``finetune.<comp>.demo_noise`` checked to be >= 0 (rad); 0.0 where unset or null."""
    sigma = sec.get("demo_noise")
    if sigma is None:
        return 0.0
    if not float(sigma) >= 0.0:
        raise UserError(f"finetune.{comp}.demo_noise={sigma}: give a sigma >= 0 in rad, e.g. 0.03, or null for none")
    return float(sigma)


def weight_average(cfg: DictConfig, comp: str, sec) -> list:
    """``[EMAWeightAveraging]`` when ``finetune.<comp>.ema`` is set (a decay per optimiser step,
    applied once per chunk of ``steps_per_call`` steps as decay ** steps), else ``[]``. Lightning
    puts the average into the module when training ends, before ``RegisterOnFitEnd`` registers it."""
    ema = ema_decay(sec, comp)
    if ema is None:
        return []
    from lightning.pytorch.callbacks import EMAWeightAveraging

    return [EMAWeightAveraging(decay=ema ** steps_per_call(cfg, comp))]


def ema_decay(sec, comp: str) -> float | None:
    """``finetune.<comp>.ema`` checked to lie in (0, 1); None where unset."""
    ema = sec.get("ema")
    if ema is not None and not 0.0 < float(ema) < 1.0:
        raise UserError(f"finetune.{comp}.ema={ema}: give a decay in (0, 1), e.g. 0.999, or null for the last weights")
    return None if ema is None else float(ema)


def finetune(spec: FinetuneSpec) -> dict:
    """Fine-tune the spec's components on the first ``demos`` demos of its task; evaluate if asked."""
    from lit_switch.evaluation.assemble import resolve_uris
    from lit_switch.evaluation.callback import EvaluationCallback
    from lit_switch.stages.inputs import dataset_tags, read_inputs

    set_threads(spec.threads)
    cfg = spec.fit.config
    comps = list(spec.components)
    inputs = read_inputs(spec.inputs)
    name, tasks, offline, demos, fp = (spec.inputs.task_name, spec.inputs.tasks, inputs.offline, inputs.demos,
                                       inputs.demo_fingerprint)
    data_tags = dataset_tags(spec.inputs.dataset, inputs.folder, len(offline))
    n = spec.inputs.demos
    used = demos[:n] if n else []
    alias, src = spec.alias, spec.source
    ensure_store(spec.store)
    c = client(spec.store)
    exp = experiment_id(spec.store, spec.experiment)
    tags = {"task": name, "task_sequence": ",".join(tasks), "demos": str(n), "finetune_seed": str(cfg.seed),
            "protocol": str(cfg.protocol), "demo_index": str(cfg.demo_index), "code_digest": code_digest(),
            **({"test_seed": str(cfg.test_seed)} if str(cfg.protocol) == "test" else {}),
            **({"pretrain_seed": str(cfg.pretrain_seed)} if cfg.pretrain_seed is not None else {}),
            "demo_fingerprint": fp, "preset": str(cfg.preset), "dataset_split": data_tags["dataset_split"],
            "dataset_fingerprint": data_tags["dataset_fingerprint"], "alias": alias if n else src}
    evaluation = EvaluationCallback(spec.evaluation, demos[0], offline, demo_fingerprint=fp) \
        if spec.evaluation is not None else None
    parent = c.create_run(exp, run_name=f"finetune-{alias if n else name + '-0demo'}", tags={**tags, "kind": "finetune"}).info.run_id
    if evaluation is not None:
        evaluation.run_id = parent
    records = []
    try:
        todo = []
        for comp in comps if n else []:
            have = aliases(spec.store, registered_name(cfg, comp))
            if src not in have:
                raise UserError(f"{registered_name(cfg, comp)} has no version @{src} to fine-tune: run `lit-switch pretrain` first")
            uri = f"models:/{registered_name(cfg, comp)}/{have[src]}"
            fit = fit_demos(cfg, comp, used)
            key = finetune_key(cfg, comp, uri, fp if fit is used else demo_fingerprint(fit),
                               data_tags["dataset_fingerprint"])
            ver = _reusable(cfg, comp, alias, key)
            if ver is not None:
                print(f"{comp}: {registered_name(cfg, comp)} version {ver} @{alias} already fine-tuned with these "
                      "settings; reused", file=sys.stderr)
                records.append({"component": comp, "version": ver, "reused": True, "finetuned_from": uri})
            else:
                todo.append((comp, uri, key, fit))
        for i, (comp, uri, key, fit) in enumerate(todo):
            last = i == len(todo) - 1
            cbs = [evaluation] if (last and evaluation is not None) else []
            records.append(finetune_one(cfg, comp, offline=offline, demos=fit, alias=alias, source_uri=uri,
                                        tags={**tags, "finetune_key": key}, parent=parent, callbacks=cbs))
        if evaluation is not None and not todo:  # nothing to fit (demos=0 or all reused): evaluate alone
            evaluation.run(resolve_uris(spec.evaluation.models, spec.evaluation.roles))
        c.log_dict(parent, {"components": records}, "finetune/components.json")
        c.set_terminated(parent, "FINISHED")
    except BaseException as e:
        mark_failed(c, parent, e)
        raise
    return {"task": name, "alias": alias if n else src, "components": records, "run_id": parent,
            "evaluation": None if evaluation is None else evaluation.result}
