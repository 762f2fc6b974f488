"""``lit-switch pretrain``: train the selected components and register each in MLflow.

Per component (issue 3, section 3): one MLflow run under ``registry.experiment`` holding the
resolved config (params and ``config.yaml``), the dataset fingerprint (tags) and the curves;
after a completed fit the module becomes a new version of ``<prefix><component>`` with alias
``pretrained_alias(cfg)`` (``pretrained`` for the default preset, ``pretrained-smoke``, ...). ``resume=true`` continues an interrupted run (same run id, from its
``last.ckpt``) and skips components whose run already became a version, so a rerun never
duplicates versions. Under DDP every rank runs this function (Lightning re-launches the
command); only global rank 0 writes state, runs or versions.

Which run a fit continues is kept locally (``<mlruns>/checkpoints/<fit>/run.json``) and in the
store: every run is tagged with its ``run_key``, so where the local file is missing (another
machine on the same tracking server, or deleted checkpoints) the newest run of the same key is
found there. With a tracking server each checkpoint is also logged to its run
(``trainer.CKPT_ARTIFACT``) and downloaded on resume when the local ``last.ckpt`` is missing:
a fit interrupted on one machine resumes on another.
"""

from __future__ import annotations

import hashlib
import json
import shutil
import time
from pathlib import Path

import lightning as L
from omegaconf import DictConfig, OmegaConf

from lit_switch.config import to_container
from lit_switch.errors import UserError
from lit_switch.evaluation.charts import log_curves
from lit_switch.registry.aliases import pretrain_seed
from lit_switch.registry.log import REGISTERED_TAG, log_and_register, registered_name
from lit_switch.registry.store import (
    HTTP_PREFIXES,
    checkpoints_dir,
    client,
    ensure_store,
    experiment_id,
)
from lit_switch.specs.stages import PretrainSpec
from lit_switch.stages.inputs import key_tags, load_dataset, written
from lit_switch.stages.resolve import dataset_of, global_rank
from lit_switch.stages.trainer import (
    LAST_CKPT,
    RegisterOnFitEnd,
    build_trainer,
    fetch_checkpoint,
    make_logger,
    set_threads,
)

STATE_FILE = "run.json"  # <ckpt_dir>/run.json: {"run_id", "component", "key", "version"}


def _components():
    """The component registry of ``lit_switch.components`` (imported late: only pretrain needs it)."""
    import lit_switch.components as comps

    return comps


def load_fit_data(cfg: DictConfig) -> tuple[list, dict[str, str]]:
    """``stages.inputs.load_dataset`` of a fit's config (what each side-by-side fit process reads)."""
    return load_dataset(dataset_of(cfg))


def run_key(cfg: DictConfig, name: str, data_tags: dict[str, str]) -> str:
    """What makes two fits the same fit (resume looks runs up by it): component config, data, seed."""
    blob = {"component": name, "section": to_container(cfg[name]) if name in cfg else None,
            "data": to_container(cfg.data), "seed": cfg.seed, "preset": cfg.preset,
            "dataset": data_tags["dataset_split"], "task": data_tags["task"],
            "fingerprint": data_tags["dataset_fingerprint"]}
    return hashlib.sha256(json.dumps(blob, sort_keys=True, default=str).encode()).hexdigest()[:12]


def _flat_params(cfg: DictConfig, name: str) -> dict[str, str]:
    keys = ("seed", "preset", "dataset", "task", "data", "trainer") + ((name,) if name in cfg else ())
    keep = {k: OmegaConf.to_container(cfg[k], resolve=True) if OmegaConf.is_config(cfg[k]) else cfg[k]
            for k in keys}
    out: dict[str, str] = {}

    def walk(prefix: str, node) -> None:
        if isinstance(node, dict):
            for k, v in node.items():
                walk(f"{prefix}.{k}" if prefix else str(k), v)
        else:
            out[f"cfg.{prefix}"] = str(node)[:500]

    walk("", keep)
    return out


def _registered_version(cfg: DictConfig, name: str, run_id: str) -> int | None:
    """The version run ``run_id`` became, None if it never completed."""
    versions = client(cfg).search_model_versions(f"name='{registered_name(cfg, name)}' and run_id='{run_id}'")
    return max((int(v.version) for v in versions), default=None)


def stored_runs(cfg: DictConfig, name: str, key: str) -> list:
    """The store's runs of this fit (``run_key``), newest first, whichever machine started them."""
    c = client(cfg)
    exp = c.get_experiment_by_name(str(cfg.registry.experiment))
    if exp is None:
        return []
    return c.search_runs([exp.experiment_id], f"tags.run_key = '{key}' and tags.component = '{name}'",
                         max_results=50, order_by=["attributes.start_time DESC"])


def registered_fits(spec: PretrainSpec) -> list[dict] | None:
    """What ``pretrain(spec)`` with ``resume=true`` would return, from the store alone (nothing is
    trained or generated), or None while a component has no registered fit of this config."""
    if not written(spec.dataset):
        return None
    tags, out = key_tags(spec.dataset, Path(spec.dataset.folder)), []
    cfg = fit_seed(spec.fit.config)  # the fits' keys hold the seed they were fitted with
    for n in spec.components:
        runs = [r for r in stored_runs(cfg, n, run_key(cfg, n, tags)) if REGISTERED_TAG in r.data.tags]
        version = _registered_version(cfg, n, runs[0].info.run_id) if runs else None
        if version is None:
            return None
        out.append({"component": n, "run_id": runs[0].info.run_id, "version": version, "resumed": False,
                    "skipped": True, "fit_s": 0.0})
    return out


def train_one(cfg: DictConfig, name: str, trajs: list, data_tags: dict[str, str]) -> dict:
    """Fit, log and register one component; return {component, run_id, version, resumed, skipped, fit_s}."""
    from mlflow.entities import Param

    rank0 = global_rank(cfg) == 0
    key = run_key(cfg, name, data_tags)
    ckpt_dir = checkpoints_dir(cfg) / f"{name}-{key}"
    state_path = ckpt_dir / STATE_FILE
    state = json.loads(state_path.read_text()) if state_path.exists() else None
    if cfg.resume and state is None:  # another machine's run of this fit, or deleted local files
        runs = stored_runs(cfg, name, key)
        state = {"run_id": runs[0].info.run_id} if runs else None
    run_id, ckpt_path = None, None
    if cfg.resume and state is not None:
        run_id = state["run_id"]
        version = _registered_version(cfg, name, run_id)
        if version is not None:
            print(f"{name}: already registered as {registered_name(cfg, name)} version {version} (run {run_id}); skipped")
            return {"component": name, "run_id": run_id, "version": version, "resumed": False,
                    "skipped": True, "fit_s": 0.0}
        last = ckpt_dir / LAST_CKPT
        if not last.exists():
            fetch_checkpoint(client(cfg), run_id, last)  # logged to the run on a tracking server
        ckpt_path = str(last) if last.exists() else None
    elif rank0 and ckpt_dir.exists():
        shutil.rmtree(ckpt_dir)  # a fresh fit: the old run's checkpoints are not ours

    comps = _components()
    L.seed_everything(int(cfg.seed), workers=True, verbose=False)
    dm = comps.datamodule_for(name, cfg, trajs)
    model = comps.build_component(name, cfg, dm)

    tracking = ensure_store(cfg)
    if rank0:
        experiment_id(cfg, str(cfg.registry.experiment))  # created with artifacts beside the DB
    tags = {**data_tags, "component": name, "run_key": key, "kind": "pretrain"}
    fresh = run_id is None
    logger = make_logger(cfg, tracking, run_id, run_name=f"{name}-{cfg.preset}", tags=tags,
                         log_checkpoints=tracking.startswith(HTTP_PREFIXES))
    if rank0:
        run_id = logger.run_id
        ckpt_dir.mkdir(parents=True, exist_ok=True)
        state_path.write_text(json.dumps({"run_id": run_id, "component": name, "key": key}))
        c = client(cfg)
        if fresh:  # params are immutable in a run: a resumed run keeps its first ones
            params = [Param(k, v) for k, v in _flat_params(cfg, name).items()]
            for i in range(0, len(params), 100):
                c.log_batch(run_id, params=params[i:i + 100])
        c.log_text(run_id, OmegaConf.to_yaml(cfg, resolve=True),
                   "config_resume.yaml" if ckpt_path else "config.yaml")

    def register(module) -> int:
        return log_and_register(cfg, module, name, run_id, tags)

    reg = RegisterOnFitEnd(register)
    trainer = build_trainer(cfg, name, ckpt_dir, logger, [reg])
    t0 = time.perf_counter()
    trainer.fit(model, datamodule=dm, ckpt_path=ckpt_path)
    fit_s = time.perf_counter() - t0
    version = reg.version
    if rank0:
        client(cfg).log_metric(run_id, "time/fit_s", fit_s)
        log_curves(client(cfg), run_id)
        state_path.write_text(json.dumps({"run_id": run_id, "component": name, "key": key, "version": version}))
        how = "resumed" if ckpt_path else "trained"
        print(f"{name}: {how} {trainer.global_step} steps in {fit_s:.1f} s; registered "
              f"{registered_name(cfg, name)} version {version} @{cfg.registry.alias} (run {run_id})")
    return {"component": name, "run_id": run_id, "version": version, "resumed": ckpt_path is not None,
            "skipped": False, "fit_s": fit_s}


def fit_seed(cfg: DictConfig) -> DictConfig:
    """``cfg`` whose ``seed`` seeds the fits: ``pretrain_seed`` where it is set (a pretraining of its
    own, registered under the ``-p<N>`` alias already in ``registry.alias``), else ``seed``. Called
    once the dataset is read: the dataset stays the one ``seed`` made."""
    ps = pretrain_seed(cfg)
    return cfg if ps is None else OmegaConf.merge(cfg, {"seed": ps, "pretrain_seed": None})


def pretrain(spec: PretrainSpec) -> list[dict]:
    """Train the spec's components on its dataset and register each; return one dict per component.

    With ``workers`` > 1 (0 = all cores) and more than one component, the components are fitted
    side by side in that many processes (``stages.parallel_fit``): the same fits, seeds and
    weights as one after another, in less wall time.
    """
    from lit_switch.stages.parallel_fit import fit_groups, plan_groups, run_groups

    names = list(spec.components)
    set_threads(spec.threads)
    trajs, data_tags = load_dataset(spec.dataset)
    if not trajs:
        raise UserError(f"dataset {data_tags['dataset_path']} has no {spec.dataset.split} episodes: regenerate it (lit-switch data generate)")
    cfg = fit_seed(spec.fit.config)
    ensure_store(spec.store)
    groups = plan_groups(cfg, names)
    if len(groups) > 1:
        by_name = run_groups(cfg, groups, load_fit_data, train_one)
        results = [by_name[n] for n in names]
    else:
        results = fit_groups(cfg, names, trajs, data_tags, train_one)
    if global_rank(cfg) == 0:
        print(json.dumps(results))
    return results
