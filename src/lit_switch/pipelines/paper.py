"""``lit-switch paper``: every experiment of docs/results.md, run or reused, then written up.

Plan order: the pretrainings of the run grid, Tables 2/4 (main: ``paper.runs`` runs per task on the
test protocol), Tables 3/5 (frozen skills), the held-out sequences of both protocols, the start
distance, Table 1 (FIST: datasets x demos, with the ideal-dataset pretraining), unseen orders, the
look-up comparison (the declared Switch variant), the probe, then threshold sensitivity. Each job
reuses its finished MLflow run (``paper.runner``), so an interrupted run continues. ``results.json``
(``paper.results``) holds every number; ``results.md``, its figures and the README's headline table
(``paper.readme``) are written from it and logged to one run of the ``lit-switch-paper`` experiment.
``dry_run=true`` prints the plan and its cost estimate (``paper.cost``) and runs nothing.

- Each job is a Ray task (``paper.cluster``) asking for ``paper.cpus`` CPUs (and ``paper.gpus``
  GPUs); jobs whose inputs are ready run side by side on whatever nodes have them free, and each
  sizes its own processes to the CPUs it got (``evaluate.workers`` unless given on the command
  line, and ``workers`` for a pretraining); ``trainer.num_threads`` stays as set. With no
  ``RAY_ADDRESS`` a local Ray of ``workers`` CPUs (the global key; 0 = all cores) is started;
  with one, the plan runs on that cluster (docs/registry.md).
- ``report=true``: only the write-up, from what the store holds.
- ``pool=true``: only the pooled report of the world's bases (``paper.bases``), from their
  results.json alone (``paper.pool``); a run of any base ends with it too.

The plan is checked against the data (``paper.checks``) and the pretrained versions before the
first job runs. The stage functions jobs call (``lit_switch.stages``) are handed to ``paper`` here
(``STAGES``): the paper package sits below the pipelines and imports none.
"""

from __future__ import annotations

import json
import os
import sys
import time
from functools import partial
from pathlib import Path

from omegaconf import DictConfig

from lit_switch.config import load_config, project_root
from lit_switch.data.store import MANIFEST, fingerprint, read_manifest
from lit_switch.data.worlds import standing
from lit_switch.errors import UserError
from lit_switch.paper import headline
from lit_switch.paper import jobs as J
from lit_switch.paper import report as R
from lit_switch.paper.checks import check_demos, held_demos
from lit_switch.paper.cluster import Later, Spec, connect, layout, run_plan, run_spec
from lit_switch.paper.cost import dry_run, plan_seconds
from lit_switch.paper.document import document, figures
from lit_switch.paper.heldout import draw_both
from lit_switch.paper.pool import load as load_results
from lit_switch.paper.pool import pool as pool_results
from lit_switch.paper.pool_document import document as pool_document
from lit_switch.paper.progress import Progress, summary
from lit_switch.paper.results import build
from lit_switch.paper.runner import REUSE, Stages, experiments, find_record, world_fingerprint
from lit_switch.paper.runs import check_grid
from lit_switch.stages.evaluate import run_evaluation
from lit_switch.stages.finetune import finetune
from lit_switch.stages.inputs import load_dataset
from lit_switch.stages.pretrain import pretrain, registered_fits
from lit_switch.stages.probe import run_probe_stage
from lit_switch.stages.resolve import dataset_of, output_dir, workers

EXPERIMENT = "lit-switch-paper"
STAGES = Stages(pretrain=pretrain, registered=registered_fits, finetune=finetune, evaluate=run_evaluation,
                probe=run_probe_stage)


def _manifest(cfg: DictConfig) -> dict | None:
    """The manifest of the dataset ``cfg`` names, None where none is written yet."""
    return read_manifest(output_dir(cfg)) if (output_dir(cfg) / MANIFEST).is_file() else None


def play_chains(cfg: DictConfig) -> list[tuple[str, ...]]:
    """The play chains of the dataset ``cfg`` names (its manifest's spec; the config's where none is written)."""
    from lit_switch.data.generation import plan_sets

    man = _manifest(cfg)
    if man is not None and "spec" in man:
        sp = man["spec"]
        return plan_sets(int(sp["seed"]), int(sp["play"]["sets"]), list(sp["play"].get("chains", [])))
    d = cfg.data.play
    return plan_sets(int(cfg.seed), int(d.sets), list(d.chains))


def _demonstrator(cfg: DictConfig):
    """The held-out check's demonstrator: (episodes per sequence, arm noise, step limit, its style,
    its tag in ``<dataset>/heldout-check.json``)."""
    from lit_switch.data.generation import expert_version
    from lit_switch.data.targets import target_style
    from lit_switch.kitchen.expert.style import Style

    n, arm_std, steps = int(cfg.paper.heldout.check_episodes), float(cfg.kitchen.reset.arm_std), int(cfg.evaluate.max_steps)
    style = Style(**(target_style(output_dir(cfg)) or {}))
    return n, arm_std, steps, style, f"{expert_version()}/{n}/{arm_std}/{steps}/{fingerprint(style.to_dict())}"


def _checks(cfg: DictConfig, tag: str) -> tuple[Path, dict, dict]:
    """``<dataset>/heldout-check.json``, all it holds, and the answers of the demonstrator ``tag`` names."""
    path = output_dir(cfg) / "heldout-check.json"
    cache = json.loads(path.read_text()) if path.is_file() else {}
    return path, cache, cache.setdefault(tag, {})


def expert_performs(cfg: DictConfig):
    """``performs(sequence)``: the world's demonstrator (the style its test demos are recorded with,
    ``data.targets.target_style``) completes ``paper.heldout.check_episodes`` episodes of it from seeds
    of their own, within the episode limit; answers cached in ``<dataset>/heldout-check.json``."""
    from lit_switch.data.protocol import protocol_seed
    from lit_switch.kitchen.expert import record_episode
    from lit_switch.kitchen.tasks import short_name

    n, arm_std, steps, style, tag = _demonstrator(cfg)
    path, cache, mine = _checks(cfg, tag)

    def performs(seq) -> bool:
        name = short_name(seq)
        if name not in mine:
            mine[name] = all(record_episode(seq, protocol_seed("heldout-check", name, i), max_steps=steps,
                                            arm_std=arm_std, style=style).success for i in range(n))
            if path.parent.is_dir():
                tmp = path.with_name(path.name + ".tmp")
                tmp.write_text(json.dumps(cache, indent=1, sort_keys=True))
                tmp.replace(path)
        return mine[name]

    return performs


def checked_performs(cfg: DictConfig):
    """``expert_performs``'s answers as far as they are cached, True for a sequence not checked yet:
    the dry run's draw, which runs no demonstrator (on a rerun, the same draw as the run's)."""
    from lit_switch.kitchen.tasks import short_name

    if _manifest(cfg) is None:
        return lambda seq: True
    mine = _checks(cfg, _demonstrator(cfg)[-1])[2]
    return lambda seq: bool(mine.get(short_name(seq), True))


def heldout_draws(cfg: DictConfig, performs=None) -> dict:
    """Both protocols' held-out sequences (``paper.heldout``; {} with ``count`` 0)."""
    from lit_switch.kitchen.tasks import parse_sequence

    h = cfg.paper.heldout
    if not int(h.count):
        return {}
    unseen = [parse_sequence(t) for t in R.task_names(cfg.paper.unseen)]
    return draw_both(play_chains(cfg), int(h.count), int(h.test_seed), int(h.dev_seed),
                     performs or expert_performs(cfg), exclude=unseen)


def data_seed(cfg: DictConfig) -> int:
    """The dataset's seed (its manifest's; the config's where none is written)."""
    man = _manifest(cfg)
    return int(man["seed"]) if man is not None and "seed" in man else int(cfg.seed)


def plan(cfg: DictConfig, draws: dict | None = None, seed: int | None = None) -> list[J.Job]:
    """Every job but the demo-centred-table ones, each after the jobs it needs. The order is the order
    of start among ready jobs (not of the results): the tables the claims read first (the grid's
    pretrainings, main, frozen, held-out), the sensitivity sweeps last, so that an interrupted run has
    measured the most of what matters; a rerun continues where it stopped. ``draws``: the held-out
    sequences (``heldout_draws``); ``seed``: the dataset's."""
    p = cfg.paper
    s = data_seed(cfg) if seed is None else int(seed)
    main, held = J.main_jobs(p, s), J.heldout_jobs(p, s, draws or {})
    return J.link([*J.pretrain_jobs(p, s), *main, *J.frozen_jobs(p, s), *held, *J.variant_jobs(p, [*main, *held]),
                   *J.start_dev_jobs(p, s), *J.start_jobs(p, s), *J.table1_jobs(p, cfg, s), *J.unseen_jobs(p, s),
                   *J.lookup_jobs(p, cfg, s), *J.probe_jobs(p, s), *J.sensitivity_jobs(p, s)])


def chosen_sigma(cfg: DictConfig, records) -> float:
    """The demo-centred tables' sigma from the development-protocol replay jobs (``jobs.choose_sigma``)."""
    replay = {(r.job.labels["task"], float(r.job.labels["sigma"])): r.result["agents"]["replay"]["success_rate"]
              for r in records if r.job.group == "start_dev"}
    return J.choose_sigma(cfg.paper, replay)


def later_jobs(cfg: DictConfig, jobs: list[J.Job], seed: int | None = None) -> list[tuple[list[str], list[str], object]]:
    """The job families written down once their needs are done: (names, needs, make(done records)).

    The demo-centred tables need the development-protocol replay jobs (they choose sigma), the main
    fine-tunings and the start-distance jobs: at the chosen sigma the demo-centred Table 2/4 job is
    the start job of that sigma (the same overrides, so the same key), which it then reuses instead
    of running it a second time beside it."""
    p = cfg.paper
    s = data_seed(cfg) if seed is None else int(seed)
    main = [j.name for j in jobs if j.group == "main"]
    dev = [j.name for j in jobs if j.group == "start_dev"]
    start = [j.name for j in jobs if j.group == "start"]
    if not dev:
        return []
    return [(J.demo_table_names(p, s), [*dev, *main, *start],
             lambda done: J.link([*jobs, *J.demo_table_jobs(p, chosen_sigma(cfg, [done[d] for d in dev]), s)])[len(jobs):])]


def _check(cfg: DictConfig) -> None:
    from lit_switch.agents.build import check_agents

    p = cfg.paper
    check_agents(p.agents)
    check_agents(p.frozen_agents)
    if p.variants:
        check_agents(p.variants)
    for t in [*p.tasks, *p.unseen, *p.sensitivity.tasks]:
        R.task_names([t])  # an unknown task fails here, before anything runs
    check_grid(int(p.runs), int(p.pretrainings))
    rows = [*J.SWITCHES, *(str(v) for v in p.variants or [] if str(v).startswith("switch_"))]
    if str(p.declared) not in rows:
        raise UserError(f"paper.declared={p.declared}: give one of {', '.join(rows)} (declared on the development "
                        "protocol; a variant must be one of paper.variants, whose rows the tables hold)")
    if str(p.reuse) not in REUSE:
        raise UserError(f"paper.reuse={p.reuse}: give code (reuse only what the same code ran) or any")
    _subset("paper.heldout.protocols", p.heldout.protocols, ("test", "development"))
    _subset("paper.heldout.where", p.heldout.where, ("in_play", "not_in_play"))
    for key in ("episodes", "other_runs"):
        if int(p[key]) < 1:
            raise UserError(f"paper.{key}={p[key]}: give at least 1")
    if cfg.report not in (False, True, "partial"):
        raise UserError(f"report={cfg.report} is not a report mode: give report=true (every job done) or "
                        "report=partial (the jobs done so far), or leave it out to run the jobs")
    if float(p.cpus) <= 0 or float(p.gpus) < 0:
        raise UserError(f"paper.cpus={p.cpus} paper.gpus={p.gpus}: the Ray resources of each job are paper.cpus > 0 "
                        "(e.g. paper.cpus=1) and paper.gpus >= 0")


def _require_pretrained(cfg: DictConfig) -> None:
    """Every component at its source alias: the jobs' keys hash those versions, so a plan started
    before the pretraining ends (on another machine) would never match the others' results."""
    from lit_switch.evaluation.assemble import aliases
    from lit_switch.registry.aliases import source_alias
    from lit_switch.registry.log import registered_name

    alias = source_alias(cfg)
    missing = [str(c) for c in cfg.components if alias not in aliases(cfg, registered_name(cfg, str(c)))]
    if missing:
        raise UserError(f"{', '.join(registered_name(cfg, c) for c in missing)} has no version @{alias}: run "
                        f"`lit-switch pretrain preset={cfg.preset} resume=true` first (on one machine only when "
                        "machines share a tracking server)")


def _pretrain_default(base: list[str]) -> None:
    """``make pretrain``'s default pretraining with the user's overrides, resumed or reused if it ran."""
    from lit_switch.stages.resolve_fits import pretrain_spec

    print("paper: the plan reads the default pretraining: lit-switch pretrain resume=true first", file=sys.stderr)
    pretrain(pretrain_spec(load_config([*base, "resume=true"])))


def _missing_line(names: list[str], total: int) -> str:
    more = f" and {len(names) - 6} more" if len(names) > 6 else ""
    return f"{len(names)} of {total} jobs are not in the store yet ({', '.join(names[:6])}{more})"


def from_store(cfg: DictConfig, jobs: list[J.Job], find, allow_missing: bool = False) -> tuple[list, list[str]]:
    """Every job's record read from the store (``report=true``) and the names of the missing ones:
    a UserError naming them unless ``allow_missing`` (``report=partial``: the records found, in plan order)."""
    found = {j.name: find(j) for j in jobs}
    for names, needs, make in later_jobs(cfg, jobs):
        if all(found.get(n) is not None for n in needs):
            for j in make(found):
                found[j.name] = find(j)
        else:
            found.update(dict.fromkeys(names))
    missing = [n for n, r in found.items() if r is None]
    if allow_missing:
        return [r for r in found.values() if r is not None], missing
    if missing:
        raise UserError(f"{_missing_line(missing, len(found))}: run them first (`lit-switch paper`, "
                        "on one machine or a Ray cluster), then report=true again")
    return list(found.values()), []


def stored_jobs(cfg: DictConfig, base: list[str], jobs: list[J.Job]) -> set[str]:
    """The names of the plan's jobs (the demo-centred ones included) that the store holds, as a run
    would reuse them; none where the world's dataset or the jobs' experiments are not there yet
    (the dry run creates nothing)."""
    from lit_switch.registry.store import client

    names = (cfg.finetune.experiment, cfg.evaluate.experiment, cfg.probe.experiment)
    if _manifest(cfg) is None or any(client(cfg).get_experiment_by_name(str(n)) is None for n in names):
        return set()
    find = partial(find_record, base, world=world_fingerprint(cfg, output_dir(cfg)), stages=STAGES)
    print(f"paper: looking up the plan's jobs in the store ({len(jobs)} and the demo-centred ones)", file=sys.stderr)
    return {r.job.name for r in from_store(cfg, jobs, find, allow_missing=True)[0]}


def paper(overrides: list[str]) -> Path | None:
    """Run (or reuse) every job, write ``<paper.out>/results.md`` and its figures; return its path
    (None for ``dry_run=true``, which only prints the plan)."""
    t0 = time.perf_counter()
    base = list(overrides)
    cfg = load_config([*base, "trainer.progress_bar=false"])
    _check(cfg)
    if cfg.pool:
        return write_pool(cfg, "lit-switch paper " + " ".join(base))
    if cfg.dry_run:
        jobs = plan(cfg, heldout_draws(cfg, performs=checked_performs(cfg)))
        print(dry_run(cfg, jobs, later_jobs(cfg, jobs), stored_jobs(cfg, base, jobs)))
        return None
    out = (project_root() / str(cfg.paper.out)).resolve()
    readme = readme_of(cfg, out)
    if readme:  # a missing block fails now, not after hours of jobs
        headline.check(readme, str(cfg.paper.readme_block))
    load_dataset(dataset_of(cfg))  # generates the default dataset if missing (as pretrain does)
    if J.reads_default_pretraining(plan(cfg, heldout_draws(cfg, performs=lambda seq: True))):
        if cfg.paper.pretrain_default:
            _pretrain_default(base)
        _require_pretrained(cfg)  # before the draws' expert checks; which jobs read it does not depend on them
    elif cfg.paper.pretrain_default:
        print("paper: no job of this plan reads the default pretraining (make pretrain's): not run", file=sys.stderr)
    draws = heldout_draws(cfg)  # the expert's check of each candidate: a minute or two, once (cached)
    jobs = plan(cfg, draws)
    if not cfg.demo:
        check_demos(jobs, held_demos(read_manifest(output_dir(cfg))), str(output_dir(cfg)))
    world = world_fingerprint(cfg, output_dir(cfg))
    experiments(cfg)  # created once here, not by jobs racing each other
    find = partial(find_record, base, world=world, stages=STAGES)
    missing: list[str] = []
    if cfg.report:
        n_later = sum(len(names) for names, _, _ in later_jobs(cfg, jobs))
        print(f"paper: reading {len(jobs) + n_later} jobs from the store, world {world}", file=sys.stderr)
        records, missing = from_store(cfg, jobs, find, allow_missing=cfg.report == "partial")
        if missing:
            print(f"paper: {_missing_line(missing, len(records) + len(missing))}: their cells read –", file=sys.stderr)
    else:
        records = _run(cfg, base, jobs, world, find)
    ran_s = time.perf_counter() - t0
    out.mkdir(parents=True, exist_ok=True)
    res = build(cfg, records, world=world, draws=draws, sigma=demo_sigma(records), task_names=R.task_names)
    res["world_standing"] = standing(output_dir(cfg))  # a human world: the realism criteria it misses
    res["missing"] = list(missing)  # report=partial: the plan's jobs not done yet (their cells read –)
    figs = figures(cfg, records, res, out)
    command = "lit-switch paper " + " ".join(base) if base else "make paper"
    text = document(cfg, res, records, command, time.perf_counter() - t0, figs, missing, docs_from(out))
    _write(out / "results.json", json.dumps(res, indent=1, sort_keys=False) + "\n")
    _write(out / "results.md", text)
    pooled = write_pool(cfg, command) if out in bases(cfg) else None  # the README block is the pool's then
    if readme and pooled is None:
        headline.write(readme, res, str(cfg.paper.readme_block))
    _log(cfg, [out / "results.md", out / "results.json"], figs, time.perf_counter() - t0)
    if not cfg.report:
        for line in summary(records, estimates(cfg, jobs), ran_s):
            print(line, file=sys.stderr)
    print(f"paper: wrote {out / 'results.md'}, {out / 'results.json'} and {len(figs)} figures in "
          f"{(time.perf_counter() - t0) / 60:.1f} min" + ("" if cfg.report else f"; the jobs' logs in {logs_of(cfg)}/"),
          file=sys.stderr)
    return out / "results.md"


def logs_of(cfg: DictConfig) -> str:
    """The folder of this plan's job logs (``paper.logs``/preset/base N), relative to the project root."""
    return f"{cfg.paper.logs}/{cfg.preset}/base{int(cfg.paper.seed)}"


def estimates(cfg: DictConfig, jobs: list[J.Job]) -> dict[str, float]:
    """Every job's estimated core-seconds (``paper.cost``), the later ones at the mean frozen job's, as ``dry_run``."""
    return plan_seconds(cfg, jobs, later_jobs(cfg, jobs))


def bases(cfg: DictConfig) -> list[Path]:
    """The results folders of this world's bases (``paper.bases``), resolved; base 0's first."""
    return [(project_root() / str(b)).resolve() for b in cfg.paper.bases or []]


def write_pool(cfg: DictConfig, command: str) -> Path:
    """Pool every base of ``paper.bases`` that holds a results.json (``paper.pool``) into
    ``<first base>/pooled.json`` and ``pooled.md``, and write the README block (``paper.readme``) from
    the pool; reads no store and runs nothing. Returns the path of pooled.md."""
    folders = bases(cfg)
    if not folders:
        raise UserError(f"paper.bases is empty for preset {cfg.preset}: name this world's results folders, base 0's "
                        "first (e.g. paper.bases=[docs,docs/rerun-seed1])")
    have = [f for f in folders if (f / "results.json").is_file()]
    if not have:
        raise UserError(f"none of paper.bases ({', '.join(map(str, cfg.paper.bases))}) holds a results.json: run "
                        f"`make paper PRESET={cfg.preset}` first")
    pooled = pool_results(load_results(have), cfg.paper.bootstrap)
    out, root = folders[0], project_root().resolve()
    out.mkdir(parents=True, exist_ok=True)
    names = [os.path.relpath(f / "results.json", root) for f in have]
    _write(out / "pooled.json", json.dumps(pooled, indent=1) + "\n")
    _write(out / "pooled.md", pool_document(pooled, names, command, docs_from(out)))
    if cfg.paper.readme and out.is_relative_to(root):
        headline.write(root / str(cfg.paper.readme), pooled, str(cfg.paper.readme_block))
    print(f"paper: pooled {len(have)} base(s) ({', '.join(names)}) into {out / 'pooled.md'}", file=sys.stderr)
    return out / "pooled.md"


def docs_from(out: Path) -> str:
    """The link prefix from ``out`` to the project's docs/ ("" for docs/, "../" for docs/human/); ""
    where ``out`` lies outside the project, whose links then name pages the reader has beside it."""
    root, here = project_root().resolve(), out.resolve()
    if not here.is_relative_to(root):
        return ""
    rel = Path(os.path.relpath(root / "docs", here)).as_posix()
    return "" if rel == "." else rel + "/"


def _subset(key: str, values, allowed: tuple[str, str]) -> None:
    """A UserError naming the values of the list setting ``key`` that are not in ``allowed``."""
    bad = [str(x) for x in values if str(x) not in allowed]
    if bad:
        raise UserError(f"{key} has {', '.join(bad)}: give a list of {allowed[0]} and/or {allowed[1]}")


def readme_of(cfg: DictConfig, out: Path) -> Path | None:
    """The README whose headline block this report rewrites: ``paper.readme``, but only for a base of
    ``paper.bases`` (the block is then their pool's) or, where none is named, for base 0 (``paper.seed``:
    another base is a rerun, compared with base 0's results, not a headline), and only when
    ``results.md`` goes inside the project (``paper.out`` elsewhere, such as a trial under /tmp,
    leaves the README alone, since its table would then name results that the repo does not hold)."""
    if not cfg.paper.readme:
        return None
    named = bases(cfg)
    rerun = out.resolve() not in named if named else int(cfg.paper.seed) != 0
    if rerun:
        why = ("paper.out is not one of paper.bases, whose pool the headline is" if named else
               f"paper.seed={cfg.paper.seed} is a rerun base; the headline is base 0's")
        print(f"paper: {cfg.paper.readme} left as it is: {why}", file=sys.stderr)
        return None
    root = project_root().resolve()
    if not out.resolve().is_relative_to(root):
        print(f"paper: {cfg.paper.readme} left as it is: paper.out ({out}) is outside the project", file=sys.stderr)
        return None
    return root / str(cfg.paper.readme)


def _run(cfg: DictConfig, base: list[str], jobs: list[J.Job], world: str, find) -> list:
    """Run every job as a Ray task (``paper.cluster``), but those ``find`` reads from the store; their records in plan order."""
    import ray

    later = [Later(tuple(names), tuple(needs), make) for names, needs, make in later_jobs(cfg, jobs)]
    n_later = sum(len(x.names) for x in later)
    started = connect(workers(cfg))
    try:
        est = estimates(cfg, jobs)
        print(f"paper: {len(jobs)} jobs (+ {n_later} demo-centred jobs), world {world}, {layout()}; estimated "
              f"{sum(est.values()) / 60:.0f} job-minutes; each job's output in {logs_of(cfg)}/", file=sys.stderr)
        spec = partial(Spec, base=tuple(base), world=world, cpus=float(cfg.paper.cpus), gpus=float(cfg.paper.gpus),
                       logs=logs_of(cfg))
        progress = Progress(est, kinds={j.name: j.kind for j in jobs})  # the later jobs' estimates among est's
        done = run_plan(jobs, partial(run_spec, stages=STAGES), spec, later=later, progress=progress,
                        later_estimate=max((est[n] for x in later for n in x.names), default=1.0), stored=find)
    finally:
        if started:
            ray.shutdown()
    order = [*(j.name for j in jobs), *(name for x in later for name in x.names)]
    return [done[x] for x in order if x in done]


def demo_sigma(records) -> float | None:
    """The sigma the demo-centred tables ran at (None where they did not run)."""
    for r in records:
        if r.job.group == "demo_main":
            return float(J.option(r.job, "evaluate.start_std"))
    return None


def _write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)  # never a half-written file


def _log(cfg: DictConfig, docs: list[Path], figs: list[Path], wall_s: float) -> None:
    from lit_switch.registry.store import client, experiment_id

    c = client(cfg)
    run = c.create_run(experiment_id(cfg, EXPERIMENT), run_name=f"paper-{cfg.preset}",
                       tags={"kind": "paper", "preset": str(cfg.preset)})
    rid = run.info.run_id
    c.log_metric(rid, "wall_s", wall_s)
    for doc in docs:
        c.log_artifact(rid, str(doc))
    for f in figs:
        c.log_artifact(rid, str(f), "img")
    c.set_terminated(rid, "FINISHED")
