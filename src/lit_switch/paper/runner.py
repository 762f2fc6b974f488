"""Run a paper job, or reuse the finished MLflow run that already holds its result.

The "world" a job runs in is the dataset's fingerprint plus the pretrained version of every
component (those of the job's own pretraining, ``job_world``), and its settings are its whole
resolved config but what only says how it runs (``NOT_SETTINGS``), with the code's digest
(``provenance.code_digest``; ``paper.reuse=any`` leaves it out): re-generating the data,
re-pretraining, a changed default (a fine-tuning recipe, an episode budget) or changed code
changes the key, so nothing stale is reused. Each run is tagged with the commit that made it
(``paper.commit``) and its code's digest (``paper.code``). A finished job's run
is tagged ``paper.key`` (and ``paper.job``, ``paper.wall_s``); a rerun finds it among the runs of
the same ``paper.job`` by recomputing the key with each run's own ``paper.code`` (``find_run``),
so ``paper.reuse=any`` also finds the runs that ``reuse=code`` made under older code, and reads
its ``evaluation/results.json`` and ``evaluation/episodes.json`` back. An
interrupted job leaves no tag (its run is FAILED), so the rerun runs it again, reusing the
versions it had already fine-tuned (``finetune_key``).

The stage functions a job calls come in as ``Stages`` (from ``pipelines.paper``), each handed
the spec of the job's config (``stages.resolve``): on its node a job resolves its config as the
command line does. This package sits above ``stages`` (whose spec resolvers it calls) and below
the pipelines, none of which it imports. ``find_record`` reads a job's result
from the store without running anything (``report=true``).
"""

from __future__ import annotations

import hashlib
import json
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from lit_switch.config import load_config, to_container
from lit_switch.paper.jobs import Job
from lit_switch.provenance import code_digest, git_commit
from lit_switch.specs.stages import EvaluateSpec, FinetuneSpec, PretrainSpec, ProbeSpec
from lit_switch.stages.resolve import evaluate_spec, probe_spec
from lit_switch.stages.resolve_fits import finetune_spec, pretrain_spec

QUIET = ("trainer.progress_bar=false",)


@dataclass(frozen=True)
class Stages:
    """The stage functions jobs run (``lit_switch.stages``): module-level functions, so a job process
    can receive them; each is handed the spec ``stages.resolve`` makes of the job's config."""

    pretrain: Callable[[PretrainSpec], list[dict]]         # pretrain's result, one dict per component
    registered: Callable[[PretrainSpec], list[dict] | None]  # the same from the store alone; None if not all there
    finetune: Callable[[FinetuneSpec], dict]               # finetune's result (its "evaluation" has the run id)
    evaluate: Callable[[EvaluateSpec], dict]               # evaluate's result (with "run_id")
    probe: Callable[[ProbeSpec], dict] | None = None       # probe's result (with "run_id"), for probe jobs


@dataclass
class Record:
    """What a job produced: its MLflow run, the evaluation result and episodes (None for pretrain),
    the commit of the code that ran it (None where unknown), and whether it ran on from a
    checkpoint (a pretraining interrupted before: ``wall_s`` is then the part run now)."""

    job: Job
    run_id: str | None
    result: dict | None
    episodes: dict | None
    wall_s: float
    reused: bool
    commit: str | None = None
    resumed: bool = False


def world_fingerprint(cfg: DictConfig, data_dir: Path) -> str:
    """Fingerprint of the dataset in ``data_dir`` + the source alias's version of every component."""
    from lit_switch.data.store import dataset_fingerprint
    from lit_switch.evaluation.assemble import aliases
    from lit_switch.registry.aliases import source_alias
    from lit_switch.registry.log import registered_name

    alias = source_alias(cfg)
    blob = {"data": dataset_fingerprint(data_dir), "alias": alias,
            "versions": {c: aliases(cfg, registered_name(cfg, c)).get(alias) for c in cfg.components}}
    return hashlib.sha256(json.dumps(blob, sort_keys=True).encode()).hexdigest()[:16]


# config entries that say how a job runs or where its report goes, not what it computes (the
# progress bar needs none: job_config always turns it off)
NOT_SETTINGS = ("paper", "report", "pool", "dry_run", "workers", "paths", "evaluate.workers")
REUSE = ("code", "any")
# keys added after runs were stored, at the default that reproduces what those runs did: left out of
# the digest at that value, so a stored job's key still matches (paper.reuse=any); another value counts
COMPAT = {"probe.mode": "subtasks", "retrieval.window": None, "switch.stall": 0, "switch.vae_stall": 20,
          "finetune.gcbc.l2sp": None,
          "finetune.gcbc.demo_noise": None, "finetune.bc.l2sp": None, "finetune.bc.demo_noise": None}


def settings_digest(cfg: DictConfig, code: str | None = None) -> str:
    """16 hex digits over the resolved config less ``NOT_SETTINGS``, and ``code``: by default the
    code's digest, "any" under ``paper.reuse=any``."""
    blob = to_container(cfg)
    if code is None:
        code = code_digest() if str(cfg.paper.reuse) == "code" else "any"
    blob["_code"] = code
    for path in (*NOT_SETTINGS, *(k for k, v in COMPAT.items() if OmegaConf.select(cfg, k) == v)):
        *up, last = path.split(".")
        node = blob
        for k in up:
            node = node.get(k, {})
        node.pop(last, None)
    return hashlib.sha256(json.dumps(blob, sort_keys=True, default=str).encode()).hexdigest()[:16]


def job_world(cfg: DictConfig, world: str) -> str:
    """``world`` with the versions the job's own pretraining registered (its ``pretrain_seed`` or ideal
    dataset: ``source_alias``), so a re-pretraining makes its jobs run again."""
    from lit_switch.evaluation.assemble import aliases
    from lit_switch.kitchen.tasks import resolve_task
    from lit_switch.registry.aliases import source_alias
    from lit_switch.registry.log import registered_name

    task = resolve_task(cfg.task)[0] if cfg.task is not None else None
    alias = source_alias(cfg, task)
    versions = {str(c): aliases(cfg, registered_name(cfg, str(c))).get(alias) for c in cfg.components}
    return hashlib.sha256(json.dumps({"world": world, "alias": alias, "versions": versions},
                                     sort_keys=True).encode()).hexdigest()[:16]


def job_key(base: list[str], job: Job, world: str) -> str:
    """``paper.key`` of ``job``: its kind, overrides, world (with its pretraining's versions),
    settings and code (without the run-only extras)."""
    cfg = job_config(base, job)
    return job.key(job_world(cfg, world), settings_digest(cfg))


def job_config(base: list[str], job: Job, extra: tuple[str, ...] = ()) -> DictConfig:
    """The job's config: the user's overrides, the job's, then ``extra`` (settings that change how
    it runs, not what it computes, such as its share of the cores; not part of its key)."""
    return load_config([*base, *job.overrides, *QUIET, *extra])


def experiments(cfg: DictConfig) -> list[str]:
    """The ids of the experiments paper jobs log to (created if missing)."""
    from lit_switch.registry.store import experiment_id

    return [experiment_id(cfg, str(cfg.finetune.experiment)), experiment_id(cfg, str(cfg.evaluate.experiment)),
            experiment_id(cfg, str(cfg.probe.experiment))]


def find_run(cfg: DictConfig, job: Job, world: str):
    """The newest FINISHED run tagged with the job's own key (the same settings under another job's
    name count: the demo-centred Table 2 at the chosen sigma is the start sweep's job), else the
    newest FINISHED run of ``job`` (``paper.job``) whose ``paper.key`` is the job's key with the
    run's own code (its ``paper.code``, or "any" where ``reuse=any`` made it), else None. Under
    ``paper.reuse=code`` only runs of the code here count; under ``any``, runs of any code."""
    from lit_switch.registry.store import client

    here, strict = code_digest(), str(cfg.paper.reuse) == "code"
    jw = job_world(cfg, world)
    keys: dict[str, str] = {}  # code -> the job's key with it

    def key_with(code: str) -> str:
        if code not in keys:
            keys[code] = job.key(jw, settings_digest(cfg, code))
        return keys[code]

    store, done, newest = client(cfg), "attributes.status = 'FINISHED'", ["attributes.start_time DESC"]
    for code in (here,) if strict else ("any", here):
        runs = store.search_runs(experiments(cfg), f"tags.`paper.key` = '{key_with(code)}' and {done}",
                                 max_results=1, order_by=newest)
        if runs:
            return runs[0]
    name = job.name.replace("'", "\\'")
    for run in store.search_runs(experiments(cfg), f"tags.`paper.job` = '{name}' and {done}", order_by=newest):
        code = run.data.tags.get("paper.code")
        if strict and code != here:
            continue
        if run.data.tags.get("paper.key") in {key_with(c) for c in (code, "any") if c}:
            return run
    return None


def read_evaluation(cfg: DictConfig, run_id: str, kind: str = "evaluate") -> tuple[dict, dict | None]:
    """(results.json, episodes.json) of an evaluation logged into ``run_id``; (probe.json, None) of a probe."""
    from lit_switch.registry.store import client

    c = client(cfg)
    with tempfile.TemporaryDirectory() as tmp:
        if kind == "probe":
            res, eps = json.loads(Path(c.download_artifacts(run_id, "probe/probe.json", tmp)).read_text()), None
        else:
            res = json.loads(Path(c.download_artifacts(run_id, "evaluation/results.json", tmp)).read_text())
            eps = json.loads(Path(c.download_artifacts(run_id, "evaluation/episodes.json", tmp)).read_text())
    res["run_id"] = run_id
    return res, eps


def _pretrain_record(cfg: DictConfig, job: Job, fits: list[dict], reused: bool) -> Record:
    """A pretrain job's record: the fits' own times (``time/fit_s`` of each run), also when skipped now."""
    from lit_switch.registry.store import client

    c = client(cfg)
    fit = sum(c.get_run(r["run_id"]).data.metrics.get("time/fit_s", 0.0) for r in fits)
    resumed = not reused and any(r.get("resumed") and not r.get("skipped") for r in fits)
    return Record(job, fits[0]["run_id"], None, None, round(fit, 1), reused, resumed=resumed)


def _stored(base: list[str], job: Job, world: str) -> Record | None:
    cfg = job_config(base, job)
    run = find_run(cfg, job, world)
    if run is None:
        return None
    res, eps = read_evaluation(cfg, run.info.run_id, job.kind)
    return Record(job, run.info.run_id, res, eps, float(run.data.tags.get("paper.wall_s", "nan")), True,
                  run.data.tags.get("paper.commit"))


def find_record(base: list[str], job: Job, world: str, stages: Stages) -> Record | None:
    """The job's record from the store alone (nothing runs), None while it is not there."""
    cfg = job_config(base, job)
    if job.kind == "pretrain":
        fits = stages.registered(pretrain_spec(cfg))
        return None if fits is None else _pretrain_record(cfg, job, fits, True)
    return _stored(base, job, world)


def run_job(base: list[str], job: Job, world: str, stages: Stages, extra: tuple[str, ...] = (),
            tags: dict[str, str] | None = None) -> Record:
    """Reuse the job's finished run, or run it (pretrain / finetune / evaluate) and tag the run;
    ``tags`` go on the runs it makes (such as ``ray.node_id``: where it ran), before ``paper.key``."""
    from lit_switch.registry.store import client

    cfg = job_config(base, job, extra)
    if job.kind == "pretrain":
        out = stages.pretrain(pretrain_spec(cfg))  # resume=true: a registered component is skipped
        for r in out:
            for k, v in (tags or {}).items():
                if not r["skipped"]:
                    client(cfg).set_tag(r["run_id"], k, v)
        return _pretrain_record(cfg, job, out, all(r["skipped"] for r in out))
    key = job_key(base, job, world)
    rec = _stored(base, job, world)
    if rec is not None:
        print(f"paper: {job.name}: reused run {rec.run_id}", file=sys.stderr)
        return rec
    print(f"paper: {job.name}: running ({job.kind} {' '.join(job.overrides)})", file=sys.stderr)
    t0 = time.perf_counter()
    if job.kind == "finetune":
        run_id = stages.finetune(finetune_spec(cfg))["evaluation"]["run_id"]
    elif job.kind == "probe":
        run_id = stages.probe(probe_spec(cfg))["run_id"]
    else:
        run_id = stages.evaluate(evaluate_spec(cfg))["run_id"]
    wall = round(time.perf_counter() - t0, 1)
    c = client(cfg)
    commit = git_commit()
    done = {**(tags or {}), "paper.job": job.name, "paper.wall_s": str(wall), "paper.code": code_digest(),
            "paper.commit": commit or "unknown", "paper.key": key}
    for k, v in done.items():
        c.set_tag(run_id, k, v)  # paper.key last: a run is reusable only once fully tagged
    res, eps = read_evaluation(cfg, run_id, job.kind)
    return Record(job, run_id, res, eps, wall, False, commit)
