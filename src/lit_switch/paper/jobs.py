"""The jobs of ``lit-switch paper``: one pretraining, fine-tuning, evaluation or probe each.

A job is a list of config overrides on top of the user's own (``preset=...``), a kind, a group
(which table it feeds) and a few labels (task, run, demos, ...). Its key hashes what makes two
jobs the same; with the world (the dataset's fingerprint and the pretrained versions it starts
from) and the code's digest it tags the MLflow run the job produced (``paper.key``), which is
how a rerun finds and reuses it.

Every cell is a set of runs (``paper.runs``): run r (``paper.runs.Run``) fine-tunes on its own
demo with its own fine-tuning seed from pretraining r mod ``paper.pretrainings`` and is scored on
its own episodes. The final tables (Tables 1-5, the held-out test sequences, the start distance
and the look-up) read the **test** protocol; the unseen orders, the held-out development
sequences, the threshold sensitivity, the choice of the demo-centred sigma and the probe (run 0's
test-demo fine-tunings, scored on development-stream episodes of its own, ``evaluation.probe``)
read the **development** protocol (``data.protocol``).

A job also names the jobs whose results it reads (``needs``, filled by ``link``), so jobs can
run side by side in an order that is always sound: an evaluation of fine-tuned models reads them
from the registry by alias (written by the fine-tuning job of the same task and run); anything
on a pretraining of its own (``pretrain_seed``) or on the ideal dataset starts from the versions
its ``pretrain`` job registers.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field, replace

from omegaconf import DictConfig

from lit_switch.kitchen.tasks import resolve_task, short_name
from lit_switch.paper.runs import Run, runs

SWITCHES = ("switch_cls", "switch_oldvae", "switch_vae")
RUN_KEYS = ("demo_index", "seed", "pretrain_seed", "protocol", "test_seed")  # what names a fine-tuned alias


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
        """``settings``: the digest of the job's resolved config and code (``runner.settings_digest``)."""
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


def _pretrain_seed(job: Job) -> str:
    return option(job, "pretrain_seed", "null")


def reads_default_pretraining(jobs: list[Job]) -> bool:
    """Whether a job of ``jobs`` starts from the default ``@pretrained`` versions (``make pretrain``'s):
    a job on the subtask-local data with no pretraining seed of its own. A rerun base's plan has none."""
    return any(j.kind != "pretrain" and _dataset(j) != "ideal" and _pretrain_seed(j) == "null" for j in jobs)


def _alias_of(job: Job) -> tuple:
    """What names a fine-tuned alias: task, demos, dataset and the run (``registry.aliases.finetuned_alias``)."""
    return (job.labels.get("task"), option(job, "demos"), _dataset(job), *(option(job, k) for k in RUN_KEYS))


def link(jobs: list[Job]) -> list[Job]:
    """``jobs`` with their ``needs``: the pretraining they start from where the plan makes it (a
    pretraining seed of its own, the ideal dataset of their task), and for an evaluation of
    fine-tuned models (demos > 0) the job that fine-tunes them. A fine-tuning no job of the plan
    makes (one done by hand before) is read from the registry as it is."""
    pretrains = {(j.labels.get("task"), _dataset(j), _pretrain_seed(j)): j.name for j in jobs if j.kind == "pretrain"}
    finetunes = {_alias_of(j): j.name for j in jobs if j.kind == "finetune"}
    out = []
    for j in jobs:
        needs = list(j.needs)
        if j.kind != "pretrain":
            task = j.labels.get("task") if _dataset(j) == "ideal" else None
            src = pretrains.get((task, _dataset(j), _pretrain_seed(j)))
            if src is not None:
                needs.append(src)
        if j.kind in ("evaluate", "probe") and int(option(j, "demos", "0")) > 0 and _alias_of(j) in finetunes:
            needs.append(finetunes[_alias_of(j)])
        out.append(replace(j, needs=tuple(dict.fromkeys(needs))))
    return out


def _list(xs) -> str:
    return "[" + ",".join(str(x) for x in xs) + "]"


def _task_name(task) -> str:
    return resolve_task(task)[0]


def grid(p: DictConfig, data_seed: int, n: int | None = None) -> list[Run]:
    """The runs of a cell: ``paper.runs`` (or the first ``n``) over ``paper.pretrainings``."""
    n = int(p.runs) if n is None else min(int(n), int(p.runs))
    return runs(data_seed, int(p.seed), n, min(int(p.pretrainings), n))


def _run(protocol: str, p: DictConfig, run: Run) -> tuple[str, ...]:
    return run.overrides(protocol, int(p.seed), int(p.episodes))


def pretrain_jobs(p: DictConfig, data_seed: int) -> list[Job]:
    """One pretraining per pretraining seed of the grid but the default one (``make pretrain``'s)."""
    seeds = sorted({r.pretrain_seed for r in grid(p, data_seed) if r.pretrain_seed is not None})
    return [Job("pretrain", "pretrain", (f"pretrain_seed={s}", "resume=true"), {"pretrain_seed": s}) for s in seeds]


def main_jobs(p: DictConfig, data_seed: int) -> list[Job]:
    """Tables 2 and 4: each run fine-tunes on its test demo and evaluates every agent."""
    return [Job("main", "finetune", (f"task={t}", "demos=1", f"agents={_list(p.agents)}", *_run("test", p, r)),
                {"task": _task_name(t), "run": r.index})
            for t in p.tasks for r in grid(p, data_seed)]


def frozen_jobs(p: DictConfig, data_seed: int) -> list[Job]:
    """Tables 3 and 5: the same fine-tuned models of each run, but the pretrained skills act."""
    return [Job("frozen", "evaluate", (f"task={t}", "demos=1", "finetune_skills=false",
                                       f"agents={_list(p.frozen_agents)}", *_run("test", p, r)),
                {"task": _task_name(t), "run": r.index})
            for t in p.tasks for r in grid(p, data_seed)]


VARIANT_GROUPS = {"main": "main_variants", "heldout": "heldout_variants", "heldout_dev": "heldout_dev_variants"}


def variant_jobs(p: DictConfig, jobs: list[Job]) -> list[Job]:
    """The switching rules beyond the paper's (``paper.variants``) on every run of Tables 2/4 and
    the held-out sequences: an evaluation of that run's fine-tuned models (the fine-tuning job's
    own overrides, its agents replaced), so the paper's jobs stay as they are."""
    if not p.variants:
        return []
    agents = f"agents={_list(p.variants)}"
    return [Job(VARIANT_GROUPS[j.group], "evaluate",
                tuple(agents if o.startswith("agents=") else o for o in j.overrides), dict(j.labels))
            for j in jobs if j.kind == "finetune" and j.group in VARIANT_GROUPS]


def heldout_jobs(p: DictConfig, data_seed: int, draws: dict) -> list[Job]:
    """The held-out sequences of the protocols in ``paper.heldout.protocols`` and of the kinds in
    ``paper.heldout.where``, every agent, every run:
    ``draws = {"test" | "development": {"in_play" | "not_in_play": [sequence, ...]}}``."""
    out = []
    for protocol, group in (("test", "heldout"), ("development", "heldout_dev")):
        if protocol not in p.heldout.protocols:
            continue
        for where, seqs in draws.get(protocol, {}).items():
            if where not in p.heldout.where:
                continue
            for seq in seqs:
                name = short_name(seq)
                out += [Job(group, "finetune", (f"task={name}", "demos=1", f"agents={_list(p.agents)}",
                                                *_run(protocol, p, r)), {"task": name, "where": where, "run": r.index})
                        for r in grid(p, data_seed)]
    return out


def table1_jobs(p: DictConfig, cfg: DictConfig, data_seed: int) -> list[Job]:
    """Table 1: FIST over datasets x demos on the test protocol, ``paper.table1.runs`` runs on the
    first pretraining (the subtask-local 1-demo cell is Table 2's FIST)."""
    t1 = p.table1
    comps = ["skill_vae"] + (["distance"] if str(cfg.retrieval.metric) == "learned" else [])
    first = grid(p, data_seed, 1)[0].pretrain_seed
    t1_runs = [replace(r, pretrain_seed=first) for r in grid(p, data_seed, int(t1.runs))]
    jobs: list[Job] = []
    for dataset in ["subtask_local"] + (["ideal"] if t1.ideal else []):
        for t in t1.tasks:
            name = _task_name(t)
            if dataset == "ideal":
                ps = f"pretrain_seed={'null' if first is None else first}"
                jobs.append(Job("table1", "pretrain", ("dataset=ideal", f"task={name}", f"components={_list(comps)}",
                                                       "resume=true", ps), {"task": name, "dataset": dataset}))
            for d in t1.demos:
                d = int(d)
                if dataset == "subtask_local" and d == 1:
                    continue  # the main job's fist row
                for r in t1_runs:
                    run = replace(r, demo_index=r.index * max(1, d))  # runs read disjoint demos
                    base = (f"task={name}", f"dataset={dataset}", f"demos={d}", "agents=[fist]", *_run("test", p, run))
                    labels = {"task": name, "dataset": dataset, "demos": d, "run": r.index}
                    if d == 0:
                        jobs.append(Job("table1", "evaluate", base, labels))
                        continue
                    epochs = max(1, round(int(cfg.finetune.skill_vae.epochs) * int(t1.skill_steps_demos) / d))
                    jobs.append(Job("table1", "finetune", (*base, f"finetune.components={_list(comps)}",
                                                           f"finetune.skill_vae.epochs={epochs}"), labels))
    return jobs


def unseen_jobs(p: DictConfig, data_seed: int) -> list[Job]:
    """The unseen orders (development protocol): fine-tune on one expert-recorded demo, every agent."""
    return [Job("unseen", "finetune", (f"task={t}", "demos=1", f"agents={_list(p.agents)}",
                                       *_run("development", p, r)), {"task": _task_name(t), "run": r.index})
            for t in p.unseen for r in grid(p, data_seed, int(p.other_runs))]


def sensitivity_jobs(p: DictConfig, data_seed: int) -> list[Job]:
    """Thresholds on the development protocol (where they are chosen): one fine-tuning per task (run
    0), then alpha = scale x calibrated for both VAE switches and the classifier's threshold."""
    sp, run = p.sensitivity, grid(p, data_seed, 1)[0]
    jobs = []
    for task in sp.tasks:
        name = _task_name(task)
        base = (f"task={task}", "demos=1", *_run("development", p, run))
        jobs.append(Job("sensitivity", "finetune", (*base, "agents=[switch_cls,switch_oldvae,switch_vae]"),
                        {"task": name, "param": "default", "value": "default"}))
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


def lookup_jobs(p: DictConfig, cfg: DictConfig, data_seed: int) -> list[Job]:
    """The other retrieval metric for gcbc, fist and the declared Switch variant, every task, on the
    main runs' models (``paper.other_runs`` of them)."""
    other = other_metric(cfg.retrieval.metric)
    agents = list(dict.fromkeys([*p.lookup.agents, str(p.declared)]))
    return [Job("lookup", "evaluate", (f"task={t}", "demos=1", f"retrieval.metric={other}", f"agents={_list(agents)}",
                                        *_run("test", p, r)), {"task": _task_name(t), "metric": other, "run": r.index})
            for t in p.tasks for r in grid(p, data_seed, int(p.other_runs))]


def probe_jobs(p: DictConfig, data_seed: int) -> list[Job]:
    """The closed-loop probe of every task (each subtask from the demo's own state: ``probe``) and
    its transit probe (each subtask from the step after the previous one's reward: ``probe_transits``)
    on run 0's fine-tuned models and test demo: development-protocol tables, since their episodes
    are development-stream seeds (``evaluation.probe.DEV_STREAM``), not the test protocol's."""
    run = grid(p, data_seed, 1)[0]
    return [Job(group, "probe", (f"task={t}", "demos=1", f"agents={_list(p.agents)}", f"trials={int(p.probe.trials)}",
                                 *mode, *_run("test", p, run)), {"task": _task_name(t)})
            for group, mode in (("probe", ()), ("probe_transits", ("probe.mode=transits",)))
            for t in p.tasks] if p.probe.trials else []


def _start(sigma: float) -> tuple[str, ...]:
    return ("evaluate.start=demo", f"evaluate.start_std={float(sigma)}")


def start_jobs(p: DictConfig, data_seed: int) -> list[Job]:
    """Success against the start distance: every agent from the demo's own first state + N(0, sigma^2)
    on the arm, each sigma of ``paper.start.sigmas``, every task (test protocol, ``other_runs`` runs)."""
    return [Job("start", "evaluate", (f"task={t}", "demos=1", f"agents={_list(p.agents)}", *_run("test", p, r), *_start(x)),
                {"task": _task_name(t), "sigma": float(x), "run": r.index})
            for t in p.tasks for x in p.start.sigmas for r in grid(p, data_seed, int(p.other_runs))]


def start_dev_jobs(p: DictConfig, data_seed: int) -> list[Job]:
    """The choice of sigma for the demo-centred tables, on the development protocol: ``replay`` (the
    demo's actions, nothing learned) at every sigma of ``paper.start.sigmas`` and every task."""
    run = grid(p, data_seed, 1)[0]
    return [Job("start_dev", "evaluate", (f"task={t}", "demos=0", "agents=[replay]", *_run("development", p, run),
                                          *_start(x)), {"task": _task_name(t), "sigma": float(x)})
            for t in p.tasks for x in p.start.sigmas]


def choose_sigma(p: DictConfig, replay: dict[tuple[str, float], float]) -> float:
    """The smallest sigma of ``paper.start.sigmas`` at which replay's development-protocol success is
    at most ``paper.start.replay_max`` on every task (where playing the demo back no longer does
    the task, closed-loop imitation has to); the largest sigma if none qualifies.
    ``replay[(task, sigma)]`` = success rate."""
    sigmas = sorted(float(x) for x in p.start.sigmas)
    tasks = sorted({t for t, _ in replay})
    for x in sigmas:
        if all(replay.get((t, x), 1.0) <= float(p.start.replay_max) for t in tasks):
            return x
    return sigmas[-1]


def demo_table_jobs(p: DictConfig, sigma: float, data_seed: int) -> list[Job]:
    """Tables 2-5 again with every episode from the demo's own first state + N(0, sigma^2)
    (test protocol, ``other_runs`` runs): the Table 2/4 job is the start job of that sigma."""
    out = []
    for t in p.tasks:
        for r in grid(p, data_seed, int(p.other_runs)):
            labels = {"task": _task_name(t), "run": r.index}
            out.append(Job("demo_main", "evaluate", (f"task={t}", "demos=1", f"agents={_list(p.agents)}",
                                                     *_run("test", p, r), *_start(sigma)), labels))
            out.append(Job("demo_frozen", "evaluate", (f"task={t}", "demos=1", "finetune_skills=false",
                                                       f"agents={_list(p.frozen_agents)}", *_run("test", p, r),
                                                       *_start(sigma)), labels))
    return out


def demo_table_names(p: DictConfig, data_seed: int) -> list[str]:
    """Their names, known before sigma is (they name the task and run only)."""
    return [j.name for j in demo_table_jobs(p, 0.0, data_seed)]
