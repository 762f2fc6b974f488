"""docs/results.md from ``results.json`` (``paper.results``): the header, every table and figure, the job list.

Every number of the document is read from the results dict; the job records only give the Jobs
table (run ids, wall times) and the switching figures (episode traces). Nothing here runs or
reads the store.
"""

from __future__ import annotations

import datetime as dt
import os
import platform
import re
from pathlib import Path

from omegaconf import DictConfig

from lit_switch.data.worlds import unaccepted
from lit_switch.paper import jobs as J
from lit_switch.paper import reference as ref
from lit_switch.paper import report as R
from lit_switch.paper.figures import profile_figure, start_curves, success_bars, switching_figure
from lit_switch.paper.results import group


def figures(cfg: DictConfig, records, res: dict, out: Path) -> list[Path]:
    img = out / "img"
    img.mkdir(parents=True, exist_ok=True)
    made = []
    tables = res["tables"]
    main = {**tables["table2"], **tables["table4"]}
    for t in main:
        rs = sorted(group(records, "main", task=t), key=lambda r: r.job.labels.get("run", 0))
        if not rs or not rs[0].episodes:
            continue
        r = rs[0]
        th = {k: v["used"] for k, v in r.result.get("alpha", {}).items()}
        th["switch_cls"] = float(cfg.switch.cls_threshold)
        f = switching_figure(t, r.episodes, th, img / f"switching-{t}.png")
        made += [f] if f else []
    agents = list(cfg.paper.agents)
    if main:
        cells = {(t, a): c for t, row in main.items() for a, c in row.items()}
        made.append(success_bars(cells, list(main), agents, img / "success.png"))
    curves = {(t, a): [(float(x), c) for x, row in rows.items() if (c := row.get(a)) is not None]
              for t, rows in tables["start"].items() for a in agents}
    if any(curves.values()):
        made.append(start_curves(curves, list(tables["start"]), agents, img / "start-distance.png",
                                 res["protocol"]["demo_sigma"]))
    for key, name, title in (("performance_profile", "profile.png", "Tables 2 and 4"),
                             ("heldout_performance_profile", "profile-heldout.png", "held-out test sequences")):
        if key in res["aggregates"]:
            made.append(profile_figure(res["aggregates"][key], img / name, f"Performance profiles over runs: {title}"))
    return made


def _header(cfg: DictConfig, res: dict, records, command: str, wall_s: float, missing, docs: str) -> list[str]:
    pr = res["protocol"]
    runs = {r.run_id or id(r): r for r in records}  # a job reusing another's run (demo_main) counts once
    compute = sum(r.wall_s for r in runs.values() if r.wall_s == r.wall_s)
    ran = [r for r in records if not r.reused]
    commits = ", ".join(f"`{c}`" for c in res["commits"]) or "unknown"
    return [
        "# Results: the paper's experiments on our data",
        "",
        "Written by `lit-switch paper` (`make paper`) from `results.json` beside it; do not edit by hand: rerun "
        "the command. What the numbers mean and where they disagree with the paper: "
        f"[imitation.md]({docs}imitation.md#results-against-the-paper).",
        "",
        f"- Command: `{command}`; preset `{cfg.preset}`; {dt.date.today().isoformat()}; "
        f"{os.cpu_count()} CPU cores ({platform.machine()}).",
        f"- Jobs: {len(records)} ({len(ran)} run now, {len(records) - len(ran)} reused); this invocation "
        f"{wall_s / 60:.1f} min; the jobs' own wall times add up to {compute / 60:.1f} job-minutes (the host's speed "
        "varies from day to day: compare job-minutes).",
        f"- Code: the runs came from commit(s) {commits}; world `{res['world']}`; reuse `{pr['reuse']}`.",
        *_standing_line(res.get("world_standing"), docs),
        *([f"- **Partial**: {len(missing)} jobs are not done yet, and their cells read –: "
           f"{', '.join(missing[:12])}{' ...' if len(missing) > 12 else ''}. `lit-switch paper` runs them."]
          if missing else []),
        f"- **Test protocol** (every final table): a cell holds {pr['runs']} runs over {pr['pretrainings']} "
        f"pretraining{'s' if pr['pretrainings'] != 1 else ''}; a run is (pretraining seed, test demo, fine-tuning seed), scored on its own {pr['episodes']} "
        f"test episodes. Test demos and episodes come from seed streams of their own (base `paper.seed` = "
        f"{pr['seed']}), read by these tables only. Table 1 holds {pr['table1_runs']} run(s) per cell on the first "
        f"pretraining; the start distance, look-up and demo-centred tables {pr['other_runs']}; the probe reads run "
        "0's models.",
        "- **Development protocol**: the dataset's `targets-<task>` demos (the expert's custom-target stream for "
        "other sequences) with the evaluation and development episode streams. Every default (budgets, EMA, demo "
        "shares, crop windows, thresholds, sigma's rule) and the declared Switch variant were chosen there, never on "
        f"the test protocol ([research notes]({docs}notes/)). The unseen orders, the held-out development sequences, the "
        "threshold sensitivity, the choice of sigma and the probe (development-stream episodes) are development-protocol tables.",
        "- Cell: **mean success over runs [95% interval] (mean reward, 0-4)**. The interval is the two-level "
        "bootstrap (the pretrainings resampled, then the runs within each), hulled with the Wilson interval over the "
        "runs' pooled episodes, which keeps the episodes' own uncertainty where every run scores the same (a one-run "
        "cell: Wilson over its episodes); results.json keeps the one-level interval (runs alone) as `ci95_runs`. "
        "`/ paper` = its printed success (reward). Call two agents different only where their intervals, or the probability of improvement's, say so.",
        f"- Declared Switch variant: **{ref.LABELS.get(pr['declared'], pr['declared'])}** (`paper.declared`), fixed on "
        "the development protocol before these tables ran. \"best Switch (max of 3)\" is the paper's reading: the "
        "largest of three estimates on the same runs, biased upward.",
        *([f"- Rules beyond the paper's (`paper.variants`): {', '.join(ref.LABELS.get(v, v) for v in cfg.paper.variants)}; "
           "rows beside its three in Tables 2/4 and the held-out sequences, on the same runs' fine-tuned models, "
           f"declared on the development protocol before any held-out test result was read ([imitation.md]({docs}imitation.md))."]
          if cfg.paper.variants else []),
        f"- Reset: arm joints perturbed by N(0, {cfg.kitchen.reset.arm_std}²) rad at every reset; retrieval "
        f"`{cfg.retrieval.metric}`; alpha `{cfg.switch.alpha_mode}`; episode limit {cfg.evaluate.max_steps} steps. "
        "`replay` (the demo's actions, open loop) and `nn` (the demo's action at the nearest demo state) learn nothing.",
        "",
    ]


def _aggregates(res: dict, prefix: str, title: str, image: str | None, level: str = "##") -> list[str]:
    a = res["aggregates"]
    if f"{prefix}iqm" not in a:
        return []
    out = [f"{level} {title}", "", *R.iqm_table(a[f"{prefix}iqm"]), ""]
    if f"{prefix}probability_of_improvement" in a:
        out += ["Probability of improvement P(X > Y) (rliable: the Mann-Whitney share of run pairs where X beats Y, "
                "averaged over tasks) with its two-level 95% interval, floored (protocol.md, \"Floors\"); above 0.5 "
                "with the lower bound above 0.5 is an improvement the runs support. results.json also holds the "
                "paired estimate (`paired_probability_of_improvement`: X and Y on the same run).", "",
                *R.improvement_table(a[f"{prefix}probability_of_improvement"],
                                     a.get(f"{prefix}probability_of_improvement_per_task")), ""]
    if image:
        out += [f"![performance profiles](img/{image})", ""]
    return out


def document(cfg: DictConfig, res: dict, records, command: str, wall_s: float, figs: list[Path],
             missing: list[str] | tuple = (), docs: str = "") -> str:
    """``missing``: the names of the plan's jobs not in the store (``report=partial``), named in the header;
    ``docs``: the path from the document's folder to the guide pages' (``""`` for docs/ itself, ``"../"``
    for docs/human/), which its links start with."""
    p, T = cfg.paper, res["tables"]
    agents, frozen = list(p.agents), list(p.frozen_agents)
    with_variants = [*agents, *(p.variants or [])]  # Tables 2/4 and the held-out sequences: the variants beside them
    best = res["aggregates"].get("best_switch", {})
    L = _header(cfg, res, records, command, wall_s, list(missing), docs)
    for key, title, ags, table, b in (("table2", "Table 2: fine-tuned on one demo, Tasks 1-3", with_variants, ref.FINETUNED, best),
                                      ("table4", "Table 4: fine-tuned on one demo, Tasks 4-5", with_variants, ref.FINETUNED, best),
                                      ("table3", "Table 3: without skill fine-tuning, Tasks 1-3", frozen, ref.FROZEN, None),
                                      ("table5", "Table 5: without skill fine-tuning, Tasks 4-5", frozen, ref.FROZEN, None)):
        if T[key]:
            L += [f"## {title}", "", *R.agent_table(T[key], ags, table, b), ""]
    L += _aggregates(res, "", "Over Tables 2 and 4: IQM and probability of improvement", "profile.png")
    draws = res["heldout"]
    for protocol, prefix, name in (("test", "heldout", "test protocol"), ("development", "heldout_dev", "development protocol")):
        if not any(T[f"{prefix}_{w}"] for w in ("in_play", "not_in_play")):
            continue
        seqs = draws.get(protocol, {})
        L += [f"## Held-out sequences, {name}: in play / not in play", "",
              f"Drawn from `paper.heldout.{'test' if protocol == 'test' else 'dev'}_seed` among the sequences the world's "
              f"demonstrator performs (the one that records its test demos): in play {', '.join(seqs.get('in_play', []))} (chains the play data holds in that order); "
              f"not in play {', '.join(seqs.get('not_in_play', []))} (a set play lacks, or another order)."
              + (" Read once, after the declaration." if protocol == "test" else " Agent-side choices are made here."), ""]
        for w, label in (("in_play", "In play"), ("not_in_play", "Not in play")):
            if T[f"{prefix}_{w}"]:
                L += [f"### {label}", "", *R.agent_table(T[f"{prefix}_{w}"], with_variants), ""]
                L += _aggregates(res, f"{prefix}_{w}_", f"{label}: IQM and probability of improvement", None, "####")
        L += _aggregates(res, f"{prefix}_", f"Held-out sequences, {name}: IQM and probability of improvement",
                         "profile-heldout.png" if protocol == "test" else None)
    sigma = res["protocol"]["demo_sigma"]
    if sigma is not None:
        dev = {t: rows.get(f"{sigma:g}", {}).get("replay") for t, rows in T["start_dev"].items()}
        chosen = ", ".join(f"{t} {R.pct(c['mean'])}" for t, c in dev.items() if c)
        L += [f"## Tables 2-5 from the demo's own start (sigma {sigma:g})", "",
              "Every episode starts at the demo's recorded first state with N(0, sigma²) rad on the arm joints "
              f"(`evaluate.start=demo`; the paper's fixed reset at sigma 0). sigma was chosen on the development "
              f"protocol: the smallest of {list(p.start.sigmas)} at which playing the demo back open loop succeeds in at "
              f"most {100 * float(p.start.replay_max):.0f}% of the episodes of every task (at {sigma:g}: {chosen}).", ""]
        for key, n, ags in (("demo_table2", "2", agents), ("demo_table4", "4", agents),
                            ("demo_table3", "3", frozen), ("demo_table5", "5", frozen)):
            if T[key]:
                L += [f"### Table {n} from the demo's start", "", *R.agent_table(T[key], ags), ""]
    if T["start"]:
        L += ["## Success against the start distance (not in the paper)", "",
              "Episodes from the demo's own first state + N(0, sigma²) rad on the 7 arm joints (test protocol): at "
              "sigma 0 they start where the demo did; the independent resets of the tables above put them about "
              f"{cfg.kitchen.reset.arm_std * 2 ** 0.5:.2f} rad apart per joint. Dashed: replay.", "",
              "![start distance](img/start-distance.png)", ""]
        for t, rows in T["start"].items():
            L += [f"### {t}", "", *R.start_table(rows, agents), ""]
    probes = (("probe", "The closed-loop probe", "Each subtask of the demo started from the demo's own recorded state where "
               "the subtask's crop window opens, with small arm noise; success = that subtask done within twice the demo's "
               "own steps (`lit-switch probe`, its own development-stream episodes, run 0's fine-tuned models and test "
               "demo). Diagnostic rows: FIST with q_psi's mean z, and the decoder alone with q_phi's z of the demo's own "
               "window."),
              ("probe_transits", "The transit probe", "Each subtask of the demo started from the step after the previous "
               "subtask's reward (the first from the demo's first state), so the transit and the approach the crops "
               "removed are inside the trial; success = that subtask done within twice the demo's own steps from there "
               "(`lit-switch probe probe.mode=transits`, the same models, demo and kind of episodes as the probe above). "
               "A column names the subtask the transit leads to."))
    for key, title, what in probes:
        if T.get(key):
            L += [f"## {title} (development protocol; not in the paper)", "", what, ""]
            for t, r in T[key].items():
                L += [f"### {t}", "", *R.probe_table(r), ""]
    L += [] if not T["table1"] else [
          f"## Table 1: FIST, subtask-local vs ideal dataset, {' / '.join(str(d) for d in p.table1.demos)} demos", "",
          "The ideal dataset is the play data minus the target's own demos (uncropped: transitions kept). "
          f"N demos: {cfg.finetune.skill_vae.epochs} x {p.table1.skill_steps_demos} / N skill-VAE epochs; the retrieval "
          "uses the first demo of each run. The 1-demo subtask-local column is Table 2's FIST.", "",
          *R.table1(T["table1"], [int(d) for d in p.table1.demos], bool(p.table1.ideal)), ""]
    figs_md = [f"![{f.stem}](img/{f.name})" for f in figs if f.stem.startswith("switching-")]
    L += ["## Figures 4 and 5: the switching score over an episode", "",
          "First test episode of run 0 for each Switch variant (fine-tuned, one demo). Black: the score "
          "(classifier output for CLS; the scan's reconstruction error at the retrieved window for VAE and OldVAE, "
          "log scale); blue dots: steps the skills acted; dashed: the threshold; green: the Table 6 crop window "
          "around each subtask the agent completed.", "", *figs_md, ""]
    L += ["## How often the skills act, inside and outside the subtask zones", "",
          "Share of steps on the skills, pooled over every run's episodes of Tables 2/4 and the unseen orders. "
          "Ideally high inside and low outside (transitions: GCBC's job). Steps of a subtask never completed count "
          "as outside.", "", *R.share_table(T["skill_shares"], ["fist", *J.SWITCHES]), ""]
    if T.get("policy_changes"):
        L += ["## Changes of policy per episode (not in the paper)", "",
              "Each switch's mean number of changes between the skills and GCBC per episode of Tables 2/4, "
              "over every run's episodes: a rule that flips every few steps hands neither policy a stretch to act.", "",
              *R.changes_table(T["policy_changes"], [a for a in with_variants if a.startswith("switch_")]), ""]
    if T.get("chain"):
        L += ["## Where the chain broke (not in the paper)", "", *R.chain_section(T["chain"], [a for a in ("gcbc", "fist", p.declared)
                                                                                    if a in with_variants]), ""]
    if T["unseen"]:
        L += ["## Unseen orders (development protocol)", "",
              "Sequences in no play demo, each fine-tuned on one demo the scripted expert recorded.", "",
              *R.agent_table(T["unseen"], agents), ""]
    if T["sensitivity"]:
        L += ["## Threshold sensitivity (development protocol)", "",
              "alpha = scale x the calibrated value (`switch.auto_scale`); `paper` = the paper's fixed alphas "
              f"({cfg.switch.alpha_vae:g} VAE, {cfg.switch.alpha_oldvae:g} OldVAE). CLS: skills when f(s, g) >= threshold.", ""]
        for t, rows in T["sensitivity"].items():
            L += [f"### {t}", "", *R.sensitivity_table(rows)]
    if T["lookup"]:
        L += ["## Look-up: Euclidean vs learned distance (not in the paper)", "",
              f"GCBC, FIST and the declared variant `{res['protocol']['declared']}`.", "", *R.lookup_table(T["lookup"]), ""]
    L += ["## Jobs", "", "| job | MLflow run | wall (s) | reused |", "|---|---|---|---|"]
    L += [f"| {r.job.name} | `{r.run_id or '-'}` | {r.wall_s:.0f} | {'yes' if r.reused else 'no'} |" for r in records]
    return "\n".join(L) + "\n"


VOLATILE = ("- Command:", "- Jobs:", "- Code:")


def measured_part(text: str) -> str:
    """``text`` (a results.md) without what two runs of the same plan differ in by design: the
    command, the wall times and the commits (the first bullets), run ids, and the Jobs table's wall and
    reused columns (its job names are kept). Two stores of the same plan give the same string."""
    body, _, jobs = text.partition("## Jobs")
    body = re.sub(r"`[0-9a-f]{32}`", "`run`", body)
    kept = [line for line in body.splitlines() if not line.startswith(VOLATILE)]
    names = [line.split(" | ")[0] for line in jobs.splitlines() if line.startswith("| ") and "`" in line]
    return "\n".join(kept + names)


def measured_json(res: dict) -> dict:
    """``results.json`` without its commits, run ids, model versions and wall times: what two stores of
    the same plan share (a version number is the order in which a store registered its fits, which
    side-by-side jobs do not fix)."""
    def strip(x):
        if isinstance(x, dict):
            return {k: strip(v) for k, v in x.items() if k not in ("run_id", "commit", "commits", "wall_s", "models")}
        if isinstance(x, list):
            return [strip(v) for v in x]
        return x
    return strip(res)


def _standing_line(st: dict | None, docs: str) -> list[str]:
    """The header line naming the realism criteria a human world misses (none for the default world)."""
    if not st or not st.get("missed"):
        return []
    fixed = "a draft" if unaccepted(st) else "its version is fixed with them missed"
    return [f"- **World**: the human world v{st['version']} misses {', '.join(st['missed'])} of the realism "
            f"criteria ({fixed}; [worlds.md]({docs}worlds.md#where-the-worlds-stand))."]
