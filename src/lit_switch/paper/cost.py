"""``lit-switch paper dry_run=true``: the plan as a job list with an estimate of what it costs.

A job's cost is core-seconds: optimiser steps x ``paper.cost.step_ms`` of its component (measured
on one CPU thread, configs/components/*.yaml) plus agent-episodes x ``paper.cost.episode_s``. The
estimate is a plan's order of magnitude, not a measurement: results.md gives the job-minutes each
job really took. A job the store already holds (a rerun's) is marked ``stored`` and left out of
what is left to run.
"""

from __future__ import annotations

from collections import Counter

from omegaconf import DictConfig

from lit_switch.paper.jobs import Job, option

DEMO_WINDOW_BATCHES = 2  # batches per epoch over one demo's skill windows (about 220 windows / 128)


def _list(text: str | None) -> list[str] | None:
    return None if text is None else [x for x in text.strip("[]").split(",") if x]


def job_seconds(cfg: DictConfig, job: Job) -> float:
    """Estimated core-seconds of ``job``."""
    c = cfg.paper.cost
    step = {k: float(v) / 1000 for k, v in c.step_ms.items()}
    episodes = int(option(job, "seeds", str(cfg.seeds)))
    agents = len(_list(option(job, "agents")) or list(cfg.agents))
    if job.kind == "pretrain":
        comps = _list(option(job, "components")) or [str(x) for x in cfg.components]
        return sum(int(cfg[k].max_steps) * step[k] for k in comps)
    if job.kind == "probe":
        return agents * 4 * int(option(job, "trials", "10")) * float(c.episode_s) / 2
    total = agents * episodes * float(c.episode_s)
    if job.kind == "finetune" and int(option(job, "demos", "1")) > 0:
        ft = cfg.finetune
        demos = int(option(job, "demos", "1"))
        for k in _list(option(job, "finetune.components")) or [str(x) for x in ft.components]:
            if k == "skill_vae":
                epochs = int(option(job, "finetune.skill_vae.epochs", str(ft.skill_vae.epochs)))
                total += epochs * DEMO_WINDOW_BATCHES * demos * step[k]
            elif k == "distance":
                total += int(ft.distance.epochs) * demos * step[k]
            else:
                total += int(ft[k].max_steps) * step[k]
    return total


def plan_seconds(cfg: DictConfig, jobs: list[Job], later) -> dict[str, float]:
    """Every job's estimated core-seconds, ``later``'s (the demo-centred ones, written down once
    sigma is chosen) at the mean frozen job's: what the dry run prints and the display weighs."""
    secs = {j.name: job_seconds(cfg, j) for j in jobs}
    frozen = [secs[j.name] for j in jobs if j.group == "frozen"]
    secs.update(dict.fromkeys((n for names, _, _ in later for n in names), sum(frozen) / len(frozen) if frozen else 0.0))
    return secs


def dry_run(cfg: DictConfig, jobs: list[Job], later, stored: set[str] = frozenset()) -> str:
    """The job list (kind, estimated minutes, whether the store holds it, name) and the totals, as
    text; ``stored``: the names of the jobs a run would reuse, left out of the estimate to run."""
    extra = [n for names, _, _ in later for n in names]
    secs = plan_seconds(cfg, jobs, later)

    def state(name: str) -> str:
        return "stored" if name in stored else "to-run"

    lines = [f"{'kind':<9} {'est. min':>8}  {'state':<6}  job"]
    lines += [f"{j.kind:<9} {secs[j.name] / 60:>8.1f}  {state(j.name)}  {j.name}" for j in jobs]
    lines += [f"{'evaluate':<9} {secs[n] / 60:>8.1f}  {state(n)}  {n} (demo-centred: written once sigma is chosen; "
              "estimated as the mean frozen job)" for n in extra]
    kinds = Counter(j.kind for j in jobs)
    total = sum(secs.values())
    left = sum(v for k, v in secs.items() if k not in stored)
    cores = int(cfg.paper.cost.cores)
    p = cfg.paper
    n_stored = sum(1 for k in secs if k in stored)
    lines += ["", f"preset {cfg.preset}: {len(jobs) + len(extra)} jobs ({', '.join(f'{v} {k}' for k, v in sorted(kinds.items()))}"
              f", {len(extra)} demo-centred); {p.runs} runs per cell over {p.pretrainings} pretrainings, {p.episodes} test "
              "episodes per run",
              f"estimate: {total / 3600:.1f} core-hours, about {total / 3600 / cores:.1f} h on {cores} cores "
              "(paper.cost; make pretrain's default pretraining not included); nothing was run"]
    if n_stored:
        lines.append(f"stored: {n_stored} of {len(secs)} jobs, which a run reuses; the other {len(secs) - n_stored}: "
                     f"{left / 3600:.1f} core-hours, about {left / 3600 / cores:.1f} h on {cores} cores")
    return "\n".join(lines)
