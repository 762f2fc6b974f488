"""docs/results.md from the job records: the header, every table and figure, the job list.

The records come from ``pipelines.paper`` (run now or reused, in plan order); the tables are
``paper.report``'s, the figures ``paper.figures``'. Nothing here runs or reads the store.
"""

from __future__ import annotations

import datetime as dt
import os
import platform
import re
from pathlib import Path

from omegaconf import DictConfig

from lit_switch.paper import jobs as J
from lit_switch.paper import report as R
from lit_switch.paper.cells import cell
from lit_switch.paper.figures import start_curves, success_bars, switching_figure


def figures(cfg: DictConfig, records, out: Path) -> list[Path]:
    img = out / "img"
    img.mkdir(parents=True, exist_ok=True)
    made = []
    tasks = R.task_names(cfg.paper.tasks)
    for t in tasks:
        rs = R.group(records, "main", task=t)
        if not rs:
            continue
        r = rs[0]
        th = {k: v["used"] for k, v in r.result.get("alpha", {}).items()}
        th["switch_cls"] = float(cfg.switch.cls_threshold)
        f = switching_figure(t, r.episodes, th, img / f"switching-{t}.png")
        made += [f] if f else []
    cells = {(t, a): cell(R.group(records, "main", task=t), a) for t in tasks for a in cfg.paper.agents}
    made.append(success_bars({k: v for k, v in cells.items() if v is not None}, tasks, list(cfg.paper.agents),
                             img / "success.png"))
    curves = R.start_curves(records, tasks, list(cfg.paper.agents))
    if curves:
        made.append(start_curves(curves, tasks, list(cfg.paper.agents), img / "start-distance.png",
                                 demo_sigma(records)))
    return made


def demo_sigma(records) -> float | None:
    """The sigma the demo-centred tables ran at (None where they did not run)."""
    for r in records:
        if r.job.group == "demo_main":
            return float(J.option(r.job, "evaluate.start_std"))
    return None


def document(cfg: DictConfig, records, command: str, wall_s: float, figs: list[Path],
             missing: list[str] | tuple = ()) -> str:
    """``missing``: the names of the plan's jobs not in the store (``report=partial``), named in the header."""
    p = cfg.paper
    tasks = R.task_names(p.tasks)
    t23, t45 = [t for t in tasks if t in ("task1", "task2", "task3")], [t for t in tasks if t in ("task4", "task5")]
    runs = {r.run_id or id(r): r for r in records}  # a job reusing another's run (demo_main) counts once
    compute = sum(r.wall_s for r in runs.values() if r.wall_s == r.wall_s)
    ran = [r for r in records if not r.reused]
    seeds = list(p.seeds)
    L = [
        "# Results: the paper's experiments on our data",
        "",
        "Written by `lit-switch paper` (`make paper`); do not edit by hand: rerun the command. "
        "What the numbers mean and where they disagree with the paper: [imitation.md](imitation.md#results-against-the-paper).",
        "",
        f"- Command: `{command}`; preset `{cfg.preset}`; {dt.date.today().isoformat()}; "
        f"{os.cpu_count()} CPU cores ({platform.machine()}).",
        f"- Jobs: {len(records)} ({len(ran)} run now, {len(records) - len(ran)} reused from earlier runs); "
        f"this invocation {wall_s / 60:.1f} min; the jobs' own wall times add up to {compute / 60:.1f} min "
        "(pretraining on the subtask-local data, done before, not included). A whole `make paper` on a fresh "
        "clone, and what dominates it: [benchmarks.md](benchmarks.md#make-paper-on-the-default-preset).",
        *([f"- **Partial**: {len(missing)} of {len(records) + len(missing)} jobs are not done yet, and their cells "
           f"read –: {', '.join(missing)}. `lit-switch paper` runs them (reusing every job above)."] if missing else []),
        f"- Protocol: one target demo per task (the first of the generated `targets-<task>` split); "
        f"{cfg.seeds} seeded evaluation episodes per agent from the evaluation seed stream (the paper's \"20 seeds\"), "
        f"fine-tuning seed(s) {seeds}"
        + (" (one fine-tuning per cell: the interval is over episodes only)." if len(seeds) == 1 else
           " (episodes pooled; `±sd` is the spread of the per-seed success rates)."),
        f"- Reset: arm joints perturbed by N(0, {cfg.kitchen.reset.arm_std}²) rad at every reset; "
        f"retrieval `{cfg.retrieval.metric}`; alpha `{cfg.switch.alpha_mode}`; episode limit {cfg.evaluate.max_steps} steps.",
        "- Cell: **ours / paper**. Ours = success [95% Wilson interval] (mean reward, 0-4); paper = its printed "
        "success (reward). `replay` (the demo's actions, open loop) and `nn` (the demo's action at the nearest "
        "demo state) use no learning.",
        "",
    ]
    if t23:
        L += ["## Table 2: fine-tuned on one demo, Tasks 1-3", "", *R.main_table(records, t23, list(p.agents), False), ""]
    if t45:
        L += ["## Table 4: fine-tuned on one demo, Tasks 4-5", "", *R.main_table(records, t45, list(p.agents), False), ""]
    if t23:
        L += ["## Table 3: without skill fine-tuning, Tasks 1-3", "",
              *R.main_table(records, t23, list(p.frozen_agents), True), ""]
    if t45:
        L += ["## Table 5: without skill fine-tuning, Tasks 4-5", "",
              *R.main_table(records, t45, list(p.frozen_agents), True), ""]
    sigma = demo_sigma(records)
    if sigma is not None:
        dev = sorted({(r.job.labels["task"], float(r.job.labels["sigma"]), r.result["agents"]["replay"]["success_rate"])
                      for r in records if r.job.group == "start_dev"})
        chosen = ", ".join(f"{t} {100 * s:.0f}%" for t, x, s in dev if x == sigma)
        L += [f"## Tables 2-5 from the demo's own start (sigma {sigma:g})", "",
              "The paper's protocol starts the demo and every evaluation episode from one fixed reset; ours start "
              "each episode from its own perturbed reset (above). Here every episode starts at the demo's recorded "
              f"first state with N(0, {sigma:g}²) rad on the arm joints (`evaluate.start=demo`). sigma was chosen on the "
              f"development stream, before these tables ran: the smallest of {list(p.start.sigmas)} at which playing the "
              f"demo back open loop (`replay`) succeeds in at most {100 * float(p.start.replay_max):.0f}% of the episodes "
              f"of every task (at {sigma:g}: {chosen}); the tables use the evaluation stream.", ""]
        for frozen in (False, True):
            agents = list(p.frozen_agents if frozen else p.agents)
            for ts, n in ((t23, "2" if not frozen else "3"), (t45, "4" if not frozen else "5")):
                if ts:
                    L += [f"### Table {n} from the demo's start", "", *R.main_table(records, ts, agents, frozen, "demo_"), ""]
    if any(r.job.group == "start" for r in records):
        L += ["## Success against the start distance (not in the paper)", "",
              "Episodes from the demo's own first state + N(0, sigma²) rad on the 7 arm joints (evaluation stream, "
              "one fine-tuning): at sigma 0 the episodes start where the demo did (the paper's fixed reset); today's "
              f"independent resets (N(0, {cfg.kitchen.reset.arm_std}²) around the nominal pose for demo and episode "
              f"alike) put them about {cfg.kitchen.reset.arm_std * 2 ** 0.5:.2f} rad apart per joint. Dashed: replay.",
              "", "![start distance](img/start-distance.png)", ""]
        for t in tasks:
            L += [f"### {t}", "", *R.start_table(records, t, list(p.agents)), ""]
    if any(r.job.group == "probe" for r in records):
        L += ["## The closed-loop probe (not in the paper)", "",
              "Each subtask of the demo started from the demo's own recorded state where the subtask's crop window "
              "opens, with small arm noise; success = that subtask done within twice the demo's own steps "
              "(`lit-switch probe`, development stream, the fine-tuned models of Tables 2/4). Diagnostic rows: FIST with "
              "q_psi's mean z, and the decoder alone with q_phi's z of the demo's own window at the retrieved index.", ""]
        for t in tasks:
            L += [f"### {t}", "", *R.probe_table(records, t), ""]
    t1 = R.task_names(p.table1.tasks)
    L += [f"## Table 1: FIST, subtask-local vs ideal dataset, {' / '.join(str(d) for d in p.table1.demos)} demos", "",
          "The ideal dataset is the play data minus the target's own demos (uncropped: transitions kept). "
          f"N demos: {cfg.finetune.skill_vae.epochs} x {p.table1.skill_steps_demos} / N skill-VAE epochs "
          "(about as many optimiser steps as one demo's); the retrieval uses the first demo only, "
          "as in the paper. The 1-demo subtask-local column is Table 2's FIST.", "",
          *R.table1(records, t1, [int(d) for d in p.table1.demos], bool(p.table1.ideal)), ""]
    figs_md = [f"![{f.stem}](img/{f.name})" for f in figs]
    L += ["## Figures 4 and 5: the switching score over an episode", "",
          "First evaluation episode of each Switch variant (fine-tuned, one demo). Black: the score "
          "(classifier output for CLS; the scan's reconstruction error at the retrieved window for VAE and OldVAE, "
          "log scale); blue dots: steps the skills acted; dashed: the threshold; green: the Table 6 crop window "
          "around each subtask the agent completed (its zone in the subtask-local data).", "", *figs_md, ""]
    L += ["## How often the skills act, inside and outside the subtask zones", "",
          "Share of steps on the skills, pooled over every evaluation episode of Tables 2/4 and the unseen orders. "
          "Ideally high inside (the skills know these stretches) and low outside (transitions: GCBC's job). "
          "Steps of a subtask the agent never completed count as outside.", "",
          *R.share_table(records, R.task_names([*p.tasks, *p.unseen]), ["fist", *J.SWITCHES]), ""]
    L += ["## Unseen orders (not in the paper)", "",
          "Sequences in no play demo, each fine-tuned on one demo the scripted expert recorded "
          "(`targets-cache/`).", "", *R.agents_table(records, "unseen", R.task_names(p.unseen), list(p.agents)), ""]
    L += ["## Threshold sensitivity (not in the paper)", "",
          "alpha = scale x the calibrated value (`switch.auto_scale`); `paper` = the paper's fixed alphas "
          f"({cfg.switch.alpha_vae:g} VAE, {cfg.switch.alpha_oldvae:g} OldVAE). CLS: skills when f(s, g) >= threshold.",
          ""]
    for t in R.task_names(p.sensitivity.tasks):
        L += [f"### {t}", "", *R.sensitivity_table(records, t)]
    lk = [r for r in records if r.job.group == "lookup"]
    if lk:
        agents = list(dict.fromkeys(a for r in lk for a in r.result["agents"]))
        L += ["## Look-up: Euclidean vs learned distance (not in the paper)", "",
              f"Best Switch variant of Tables 2/4: `{agents[-1]}`.", "",
              *R.lookup_table(records, tasks, agents, str(cfg.retrieval.metric)), ""]
    L += ["## Jobs", "", "| job | MLflow run | wall (s) | reused |", "|---|---|---|---|"]
    L += [f"| {r.job.name} | `{r.run_id or '-'}` | {r.wall_s:.0f} | {'yes' if r.reused else 'no'} |" for r in records]
    return "\n".join(L) + "\n"


def measured_part(text: str) -> str:
    """``text`` (a results.md) without what two runs of the same plan differ in by design: the
    command and the wall times (the first two bullets), run ids, and the Jobs table's wall and
    reused columns (its job names are kept). Two stores of the same plan give the same string."""
    body, _, jobs = text.partition("## Jobs")
    body = re.sub(r"`[0-9a-f]{32}`", "`run`", body)
    kept = [line for line in body.splitlines() if not line.startswith(("- Command:", "- Jobs:"))]
    names = [line.split(" | ")[0] for line in jobs.splitlines() if line.startswith("| ") and "`" in line]
    return "\n".join(kept + names)
