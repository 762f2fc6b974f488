"""The jobs of ``lit-switch paper``: one fine-tuning, evaluation or pretraining each.

A job is a list of config overrides on top of the user's own (``preset=...``), a kind, a group
(which table it feeds) and a few labels (task, seed, demos, ...). Its key hashes what makes two
jobs the same; with the dataset's fingerprint and the pretrained versions it tags the MLflow run
the job produced (``paper.key``), which is how a rerun finds and reuses it.

A job also names the jobs whose results it reads (``needs``, filled by ``link``), so jobs can
run side by side and on other machines in an order that is always sound: an evaluation of
fine-tuned models reads them from the registry by alias (``<task>-<N>demo-s<seed>``, written by
the fine-tuning job of the same task, demos, seed and dataset); anything on the ideal dataset
starts from the versions its ``pretrain`` job registers; the look-up jobs need every main job
(they evaluate the best Switch variant of Tables 2/4).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field, replace

from omegaconf import DictConfig

from lit_switch.kitchen.tasks import resolve_task

SWITCHES = ("switch_cls", "switch_oldvae", "switch_vae")


@dataclass(frozen=True)
class Job:
    """``kind``: finetune | evaluate | probe | pretrain; ``overrides``: key=value on top of the user's;
    ``needs``: names of the jobs that must be done first (not part of the key)."""

    group: str
    kind: str
    overrides: tuple[str, ...]
    labels: dict = field(default_factory=dict, compare=False, hash=False)
    needs: tuple[str, ...] = field(default=(), compare=False)

    @property
    def name(self) -> str:
        return f"{self.group}/" + "/".join(f"{k}={v}" for k, v in self.labels.items())

    def key(self, world: str, settings: str = "") -> str:
        """``settings``: the digest of the job's resolved config (``runner.settings_digest``)."""
        blob = {"kind": self.kind, "overrides": sorted(self.overrides), "world": world, "settings": settings}
        return hashlib.sha256(json.dumps(blob, sort_keys=True).encode()).hexdigest()[:16]


def option(job: Job, key: str, default: str | None = None) -> str | None:
    """The value the job's overrides give ``key`` (``demos``, ``seed``, ``dataset``, ...), else ``default``."""
    for o in job.overrides:
        k, _, v = o.partition("=")
        if k == key:
            return v
    return default


def _dataset(job: Job) -> str:
    return option(job, "dataset", "subtask_local")


def _alias_of(job: Job) -> tuple:
    """What names a fine-tuned alias: task, demos, seed, dataset (``registry.aliases.finetuned_alias``)."""
    return job.labels.get("task"), option(job, "demos"), option(job, "seed"), _dataset(job)


def link(jobs: list[Job]) -> list[Job]:
    """``jobs`` with their ``needs``: the ideal-dataset pretraining of their task, and for an
    evaluation of fine-tuned models (demos > 0) the job that fine-tunes them. A fine-tuning no
    job of the plan makes (one done by hand before) is read from the registry as it is."""
    pretrains = {j.labels["task"]: j.name for j in jobs if j.kind == "pretrain"}
    finetunes = {_alias_of(j): j.name for j in jobs if j.kind == "finetune"}
    out = []
    for j in jobs:
        needs = list(j.needs)
        if j.kind != "pretrain" and _dataset(j) == "ideal" and j.labels.get("task") in pretrains:
            needs.append(pretrains[j.labels["task"]])
        if j.kind in ("evaluate", "probe") and int(option(j, "demos", "0")) > 0 and _alias_of(j) in finetunes:
            needs.append(finetunes[_alias_of(j)])
        out.append(replace(j, needs=tuple(dict.fromkeys(needs))))
    return out


def _list(xs) -> str:
    return "[" + ",".join(str(x) for x in xs) + "]"


def _task_name(task: str) -> str:
    return resolve_task(task)[0]


def main_jobs(p: DictConfig) -> list[Job]:
    """Tables 2 and 4: fine-tune on one demo, evaluate every agent; one job per task and seed."""
    return [Job("main", "finetune", (f"task={t}", "demos=1", f"seed={s}", f"agents={_list(p.agents)}"),
                {"task": _task_name(t), "seed": int(s)})
            for t in p.tasks for s in p.seeds]


def frozen_jobs(p: DictConfig) -> list[Job]:
    """Tables 3 and 5: the same fine-tuned models, but the pretrained skills act."""
    return [Job("frozen", "evaluate", (f"task={t}", "demos=1", f"seed={s}", "finetune_skills=false",
                                       f"agents={_list(p.frozen_agents)}"), {"task": _task_name(t), "seed": int(s)})
            for t in p.tasks for s in p.seeds]


def table1_jobs(p: DictConfig, cfg: DictConfig) -> list[Job]:
    """Table 1: FIST over datasets x demos (the subtask-local 1-demo cell is Table 2's FIST)."""
    t1 = p.table1
    comps = ["skill_vae"] + (["distance"] if str(cfg.retrieval.metric) == "learned" else [])
    jobs: list[Job] = []
    for dataset in ["subtask_local"] + (["ideal"] if t1.ideal else []):
        for t in t1.tasks:
            name = _task_name(t)
            if dataset == "ideal":
                jobs.append(Job("table1", "pretrain", ("dataset=ideal", f"task={name}", f"components={_list(comps)}",
                                                       "resume=true"), {"task": name, "dataset": dataset}))
            for d in t1.demos:
                d = int(d)
                if dataset == "subtask_local" and d == 1:
                    continue  # the main job's fist row
                for s in p.seeds:
                    base = (f"task={name}", f"dataset={dataset}", f"demos={d}", f"seed={s}", "agents=[fist]")
                    labels = {"task": name, "dataset": dataset, "demos": d, "seed": int(s)}
                    if d == 0:
                        jobs.append(Job("table1", "evaluate", base, labels))
                        continue
                    epochs = max(1, round(int(cfg.finetune.skill_vae.epochs) * int(t1.skill_steps_demos) / d))
                    jobs.append(Job("table1", "finetune", (*base, f"finetune.components={_list(comps)}",
                                                           f"finetune.skill_vae.epochs={epochs}"), labels))
    return jobs


def unseen_jobs(p: DictConfig) -> list[Job]:
    """Sequences in no play demo: fine-tune on one (expert-recorded) demo, evaluate every agent."""
    return [Job("unseen", "finetune", (f"task={t}", "demos=1", f"seed={s}", f"agents={_list(p.agents)}"),
                {"task": _task_name(t), "seed": int(s)})
            for t in p.unseen for s in p.seeds]


def sensitivity_jobs(p: DictConfig) -> list[Job]:
    """alpha = scale x calibrated for both VAE switches; the classifier's threshold; first seed; per task."""
    sp, s = p.sensitivity, int(p.seeds[0])
    jobs = []
    for task in sp.tasks:
        base = (f"task={task}", "demos=1", f"seed={s}")
        name = _task_name(task)
        jobs += [Job("sensitivity", "evaluate", (*base, "agents=[switch_oldvae,switch_vae]", f"switch.auto_scale={x}"),
                     {"task": name, "param": "alpha_scale", "value": float(x)}) for x in sp.alpha_scales]
        jobs.append(Job("sensitivity", "evaluate", (*base, "agents=[switch_oldvae,switch_vae]", "switch.alpha_mode=fixed"),
                        {"task": name, "param": "alpha_scale", "value": "paper"}))
        jobs += [Job("sensitivity", "evaluate", (*base, "agents=[switch_cls]", f"switch.cls_threshold={x}"),
                     {"task": name, "param": "cls_threshold", "value": float(x)}) for x in sp.cls_thresholds]
    return jobs


def other_metric(metric: str) -> str:
    """The look-up the comparison runs beside the configured one."""
    return "learned" if str(metric) == "euclidean" else "euclidean"


def lookup_jobs(p: DictConfig, cfg: DictConfig, best_switch: str) -> list[Job]:
    """The other retrieval metric for gcbc, fist and the best Switch variant, every task, first seed;
    each needs every main job (the best variant is chosen from all of them)."""
    other = other_metric(cfg.retrieval.metric)
    agents = [*p.lookup.agents, best_switch]
    s = int(p.seeds[0])
    needs = tuple(j.name for j in main_jobs(p))
    return [Job("lookup", "evaluate", (f"task={t}", "demos=1", f"seed={s}", f"retrieval.metric={other}",
                                        f"agents={_list(agents)}"), {"task": _task_name(t), "metric": other}, needs)
            for t in p.tasks]


def lookup_names(p: DictConfig, cfg: DictConfig) -> list[str]:
    """The look-up jobs' names, known before the best Switch variant is (they name task and metric only)."""
    return [j.name for j in lookup_jobs(p, cfg, SWITCHES[0])]


def probe_jobs(p: DictConfig) -> list[Job]:
    """The closed-loop probe of every task (each subtask from the demo's own state; development
    stream) on the main fine-tuning's models, first seed."""
    s = int(p.seeds[0])
    return [Job("probe", "probe", (f"task={t}", "demos=1", f"seed={s}", f"agents={_list(p.agents)}",
                                   f"trials={int(p.probe.trials)}"), {"task": _task_name(t)})
            for t in p.tasks] if p.probe.trials else []


def _start(sigma: float) -> tuple[str, ...]:
    return ("evaluate.start=demo", f"evaluate.start_std={float(sigma)}")


def start_jobs(p: DictConfig) -> list[Job]:
    """Success against the start distance: every agent from the demo's own first state + N(0, sigma^2)
    on the arm, each sigma of ``paper.start.sigmas``, every task, first seed (evaluation stream)."""
    s = int(p.seeds[0])
    return [Job("start", "evaluate", (f"task={t}", "demos=1", f"seed={s}", f"agents={_list(p.agents)}", *_start(x)),
                {"task": _task_name(t), "sigma": float(x)}) for t in p.tasks for x in p.start.sigmas]


def start_dev_jobs(p: DictConfig) -> list[Job]:
    """The choice of sigma for the demo-centred tables, on the development stream: ``replay`` at
    every sigma of ``paper.start.sigmas`` and every task (nothing learned is evaluated to choose it)."""
    s = int(p.seeds[0])
    return [Job("start_dev", "evaluate", (f"task={t}", "demos=1", f"seed={s}", "agents=[replay]",
                                          "evaluate.stream=development", *_start(x)),
                {"task": _task_name(t), "sigma": float(x)}) for t in p.tasks for x in p.start.sigmas]


def choose_sigma(p: DictConfig, replay: dict[tuple[str, float], float]) -> float:
    """The smallest sigma of ``paper.start.sigmas`` at which replay's development-stream success is
    at most ``paper.start.replay_max`` on every task (where playing the demo back no longer does
    the task, closed-loop imitation has to); the largest sigma if none qualifies.
    ``replay[(task, sigma)]`` = success rate."""
    sigmas = sorted(float(x) for x in p.start.sigmas)
    tasks = sorted({t for t, _ in replay})
    for x in sigmas:
        if all(replay.get((t, x), 1.0) <= float(p.start.replay_max) for t in tasks):
            return x
    return sigmas[-1]


def demo_table_jobs(p: DictConfig, sigma: float) -> list[Job]:
    """Tables 2-5 again with every episode from the demo's own first state + N(0, sigma^2)."""
    s = int(p.seeds[0])
    out = []
    for t in p.tasks:
        base = (f"task={t}", "demos=1", f"seed={s}", *_start(sigma))
        out.append(Job("demo_main", "evaluate", (*base, f"agents={_list(p.agents)}"), {"task": _task_name(t)}))
        out.append(Job("demo_frozen", "evaluate", (*base, "finetune_skills=false", f"agents={_list(p.frozen_agents)}"),
                       {"task": _task_name(t)}))
    return out


def demo_table_names(p: DictConfig) -> list[str]:
    """Their names, known before sigma is (they name the task only)."""
    return [j.name for j in demo_table_jobs(p, 0.0)]
