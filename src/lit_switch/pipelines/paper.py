"""``lit-switch paper``: every experiment of docs/results.md, run or reused, then written up.

Plan order: Tables 2/4 (main), Tables 3/5 (frozen skills), Table 1 (FIST: datasets x demos,
with the ideal-dataset pretraining), unseen orders, threshold sensitivity, then the look-up
comparison (it needs the best Switch variant of the main tables). Each job reuses its finished
MLflow run (``paper.runner``), so an interrupted run continues. The document, the figures and a
summary are logged to one run of the ``lit-switch-paper`` experiment.

- Each job is a Ray task (``paper.cluster``) asking for ``paper.cpus`` CPUs (and ``paper.gpus``
  GPUs); jobs whose inputs are ready run side by side on whatever nodes have them free, and each
  sizes its own processes to the CPUs it got (``evaluate.workers`` unless given on the command
  line, and ``workers`` for a pretraining); ``trainer.num_threads`` stays as set. With no
  ``RAY_ADDRESS`` a local Ray of ``workers`` CPUs (the global key; 0 = all cores) is started;
  with one, the plan runs on that cluster (docs/registry.md).
- ``report=true``: only the write-up, from what the store holds.

The plan is checked against the data (``paper.checks``) and the pretrained versions before the
first job runs. The stage functions jobs call are handed to ``paper`` here (``STAGES``): the
paper package sits below the pipelines and imports none.
"""

from __future__ import annotations

import sys
import time
from functools import partial
from pathlib import Path

from omegaconf import DictConfig

from lit_switch.config import load_config, project_root
from lit_switch.data.store import read_manifest
from lit_switch.errors import UserError
from lit_switch.paper import jobs as J
from lit_switch.paper import report as R
from lit_switch.paper.cells import cell
from lit_switch.paper.checks import check_demos, held_demos
from lit_switch.paper.cluster import Later, Spec, connect, layout, run_plan, run_spec
from lit_switch.paper.document import document, figures
from lit_switch.paper.runner import Stages, experiments, find_record, world_fingerprint
from lit_switch.pipelines.evaluate import evaluate
from lit_switch.pipelines.finetune import finetune
from lit_switch.pipelines.generate import output_dir, workers
from lit_switch.pipelines.pretrain import load_dataset, pretrain, registered_fits
from lit_switch.pipelines.probe import probe

EXPERIMENT = "lit-switch-paper"
STAGES = Stages(pretrain=pretrain, registered=registered_fits, finetune=finetune, evaluate=evaluate, probe=probe)


def best_switch(records, tasks: list[str]) -> str:
    """The Switch variant with the highest mean success over the main tables (then reward, then name)."""
    def score(v):
        cs = [cell(R.group(records, "main", task=t), v) for t in tasks]
        cs = [c for c in cs if c is not None]
        return (sum(c.success for c in cs) / max(1, len(cs)), sum(c.reward for c in cs) / max(1, len(cs)))

    return max(J.SWITCHES, key=lambda v: (*score(v), v))


def plan(cfg: DictConfig) -> list[J.Job]:
    """Every job but the look-up and demo-centred-table ones, each after the jobs it needs. The order
    is the order of start among ready jobs (not of the results): the tables the issue's targets read
    first (main, the start-distance figure), the sensitivity sweeps last, so that an interrupted run
    has measured the most of what matters; a rerun continues where it stopped."""
    p = cfg.paper
    return J.link([*J.main_jobs(p), *J.frozen_jobs(p), *J.start_dev_jobs(p), *J.start_jobs(p),
                   *J.table1_jobs(p, cfg), *J.unseen_jobs(p), *J.probe_jobs(p), *J.sensitivity_jobs(p)])


def chosen_sigma(cfg: DictConfig, records) -> float:
    """The demo-centred tables' sigma from the development-stream replay jobs (``jobs.choose_sigma``)."""
    replay = {(r.job.labels["task"], float(r.job.labels["sigma"])): r.result["agents"]["replay"]["success_rate"]
              for r in records if r.job.group == "start_dev"}
    return J.choose_sigma(cfg.paper, replay)


def later_jobs(cfg: DictConfig, jobs: list[J.Job]) -> list[tuple[list[str], list[str], object]]:
    """The job families written down once their needs are done: (names, needs, make(done records)).

    The look-up jobs need every main job (they evaluate the best Switch variant); the demo-centred
    tables need the development-stream replay jobs (they choose sigma), the main fine-tunings and
    the start-distance jobs: at the chosen sigma the demo-centred Table 2/4 job is the start job of
    that sigma (the same overrides, so the same key), which it then reuses instead of running it
    a second time beside it."""
    p, tasks = cfg.paper, R.task_names(cfg.paper.tasks)
    main = [j.name for j in jobs if j.group == "main"]
    dev = [j.name for j in jobs if j.group == "start_dev"]
    start = [j.name for j in jobs if j.group == "start"]
    out = [(J.lookup_names(p, cfg), main,
            lambda done: J.lookup_jobs(p, cfg, best_switch([done[m] for m in main], tasks)))]
    if dev:
        out.append((J.demo_table_names(p), [*dev, *main, *start],
                    lambda done: J.link([*jobs, *J.demo_table_jobs(p, chosen_sigma(cfg, [done[d] for d in dev]))])[len(jobs):]))
    return out


def _check(cfg: DictConfig) -> None:
    from lit_switch.agents.build import check_agents

    p = cfg.paper
    check_agents(p.agents)
    check_agents(p.frozen_agents)
    for t in [*p.tasks, *p.unseen, *p.sensitivity.tasks]:
        R.task_names([t])  # an unknown task fails here, before anything runs
    if not p.seeds:
        raise UserError("paper.seeds is empty: give at least one fine-tuning seed, e.g. paper.seeds=[0]")
    if cfg.report not in (False, True, "partial"):
        raise UserError(f"report={cfg.report} is not a report mode: give report=true (every job done) or "
                        "report=partial (the jobs done so far), or leave it out to run the jobs")
    if float(p.cpus) <= 0 or float(p.gpus) < 0:
        raise UserError(f"paper.cpus={p.cpus} paper.gpus={p.gpus}: the Ray resources of each job are paper.cpus > 0 "
                        "(e.g. paper.cpus=1) and paper.gpus >= 0")


def _require_pretrained(cfg: DictConfig) -> None:
    """Every component at its source alias: the jobs' keys hash those versions, so a plan started
    before the pretraining ends (on another machine) would never match the others' results."""
    from lit_switch.evaluation.assemble import aliases, source_alias
    from lit_switch.registry.log import registered_name

    alias = source_alias(cfg)
    missing = [str(c) for c in cfg.components if alias not in aliases(cfg, str(c))]
    if missing:
        raise UserError(f"{', '.join(registered_name(cfg, c) for c in missing)} has no version @{alias}: run "
                        f"`lit-switch pretrain preset={cfg.preset} resume=true` first (on one machine only when "
                        "machines share a tracking server)")


def _missing_line(names: list[str], total: int) -> str:
    more = f" and {len(names) - 6} more" if len(names) > 6 else ""
    return f"{len(names)} of {total} jobs are not in the store yet ({', '.join(names[:6])}{more})"


def from_store(cfg: DictConfig, jobs: list[J.Job], find, partial: bool = False) -> tuple[list, list[str]]:
    """Every job's record read from the store (``report=true``) and the names of the missing ones:
    a UserError naming them unless ``partial`` (``report=partial``: the records found, in plan order)."""
    found = {j.name: find(j) for j in jobs}
    for names, needs, make in later_jobs(cfg, jobs):
        if all(found.get(n) is not None for n in needs):
            for j in make(found):
                found[j.name] = find(j)
        else:
            found.update(dict.fromkeys(names))
    missing = [n for n, r in found.items() if r is None]
    if partial:
        return [r for r in found.values() if r is not None], missing
    if missing:
        raise UserError(f"{_missing_line(missing, len(found))}: run them first (`lit-switch paper`, "
                        "on one machine or a Ray cluster), then report=true again")
    return list(found.values()), []


def paper(overrides: list[str]) -> Path:
    """Run (or reuse) every job, write ``<paper.out>/results.md`` and its figures; return its path."""
    t0 = time.perf_counter()
    base = list(overrides)
    cfg = load_config([*base, "trainer.progress_bar=false"])
    _check(cfg)
    load_dataset(cfg)  # generates the default dataset if missing (as pretrain does)
    jobs = plan(cfg)
    if not cfg.demo:
        check_demos(jobs, held_demos(read_manifest(output_dir(cfg))), str(output_dir(cfg)))
    _require_pretrained(cfg)
    world = world_fingerprint(cfg, output_dir(cfg))
    experiments(cfg)  # created once here, not by jobs racing each other
    find = partial(find_record, base, world=world, stages=STAGES)
    missing: list[str] = []
    if cfg.report:
        n_later = sum(len(names) for names, _, _ in later_jobs(cfg, jobs))
        print(f"paper: reading {len(jobs) + n_later} jobs from the store, world {world}", file=sys.stderr)
        records, missing = from_store(cfg, jobs, find, partial=cfg.report == "partial")
        if missing:
            print(f"paper: {_missing_line(missing, len(records) + len(missing))}: their cells read –", file=sys.stderr)
    else:
        records = _run(cfg, base, jobs, world)
    out = (project_root() / str(cfg.paper.out)).resolve()
    out.mkdir(parents=True, exist_ok=True)
    figs = figures(cfg, records, out)
    command = "lit-switch paper " + " ".join(base) if base else "make paper"
    text = document(cfg, records, command, time.perf_counter() - t0, figs, missing)
    tmp = out / "results.md.tmp"
    tmp.write_text(text)
    tmp.replace(out / "results.md")
    _log(cfg, out / "results.md", figs, time.perf_counter() - t0)
    print(f"paper: wrote {out / 'results.md'} and {len(figs)} figures in {(time.perf_counter() - t0) / 60:.1f} min",
          file=sys.stderr)
    return out / "results.md"


def _run(cfg: DictConfig, base: list[str], jobs: list[J.Job], world: str) -> list:
    """Run every job as a Ray task (``paper.cluster``); their records in plan order."""
    import ray

    later = [Later(tuple(names), tuple(needs), make) for names, needs, make in later_jobs(cfg, jobs)]
    n_later = sum(len(x.names) for x in later)
    started = connect(workers(cfg))
    try:
        print(f"paper: {len(jobs)} jobs (+ {n_later} look-up and demo-centred jobs), world {world}, {layout()}",
              file=sys.stderr)
        spec = partial(Spec, base=tuple(base), world=world, cpus=float(cfg.paper.cpus), gpus=float(cfg.paper.gpus))
        done = run_plan(jobs, partial(run_spec, stages=STAGES), spec, later=later)
    finally:
        if started:
            ray.shutdown()
    order = [*(j.name for j in jobs), *(name for x in later for name in x.names)]
    return [done[x] for x in order if x in done]


def _log(cfg: DictConfig, doc: Path, figs: list[Path], wall_s: float) -> None:
    from lit_switch.registry.store import client, experiment_id

    c = client(cfg)
    run = c.create_run(experiment_id(cfg, EXPERIMENT), run_name=f"paper-{cfg.preset}",
                       tags={"kind": "paper", "preset": str(cfg.preset)})
    rid = run.info.run_id
    c.log_metric(rid, "wall_s", wall_s)
    c.log_artifact(rid, str(doc))
    for f in figs:
        c.log_artifact(rid, str(f), "img")
    c.set_terminated(rid, "FINISHED")
