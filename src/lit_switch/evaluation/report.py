"""The evaluation table and its MLflow record.

``format_table``: one row per agent: success rate [95% CI], mean reward [95% CI] (0-4),
ordered-success rate, mean episode length, skill share, policy switches per episode. ``log_evaluation`` logs params, one
metric per agent and quantity (``gcbc.success_rate``), tags naming every model version used
(``model.<role>``), and the artifacts ``results.json``, ``table.md`` and ``episodes.json``
(per-episode traces), into the given run or a new run of ``evaluate.experiment``.
"""

from __future__ import annotations

import json

from lit_switch.evaluation.chain import MODES as CHAIN_MODES
from lit_switch.specs.evaluation import EvaluationSpec
from lit_switch.specs.store import Store

METRICS = ("success_rate", "mean_reward", "ordered_success_rate", "mean_length", "skill_steps", "skill_share",
           "switches")


def format_table(result: dict) -> str:
    """Markdown table of ``result["agents"]``."""
    start = ("from the demo's first state" if result.get("start") == "demo" else "from perturbed resets")
    head = (f"task {result['task']} ({', '.join(result['tasks'])}), {result['seeds']} seeded episodes per agent "
            f"({result.get('protocol', 'development')} protocol, {result.get('stream', 'evaluation')} stream) {start}, "
            f"arm noise {result['arm_std']}, "
            f"retrieval {result['retrieval']}")
    rows = ["| agent | success [95% CI] | reward 0-4 [95% CI] | ordered | length | skill share | switches |",
            "|---|---|---|---|---|---|---|"]
    for name, m in result["agents"].items():
        lo, hi = m["success_ci95"]
        rlo, rhi = m["reward_ci95"]
        rows.append(f"| {name} | {100 * m['success_rate']:.0f}% [{100 * lo:.0f}, {100 * hi:.0f}] | "
                    f"{m['mean_reward']:.2f} [{rlo:.2f}, {rhi:.2f}] | {100 * m['ordered_success_rate']:.0f}% | "
                    f"{m['mean_length']:.0f} | {m['skill_share']:.2f} | {m.get('switches', float('nan')):.1f} |")
    alpha = "; ".join(f"{k}: alpha {v['mode']} = {v['used']:.4g} (fixed {v['fixed']:.4g}, auto {v['auto']:.4g} "
                      f"on {v['calibrated_on']} windows)"
                      for k, v in result.get("alpha", {}).items())
    one = ("One run (one pretraining, demo and fine-tuning seed): the intervals are over its episodes only; "
           "`make paper` gives each cell over runs (docs/results.md).")
    chain = chain_lines(result["agents"])
    return "\n".join([head, "", *rows, "", one] + (["", alpha] if alpha else []) + (["", *chain] if chain else [])) + "\n"


def chain_lines(agents: dict) -> list[str]:
    """Where each agent's failed episodes broke (``evaluation.chain``): one line per agent."""
    from lit_switch.evaluation.chain import REGRESS_STEPS, STALL_STEPS, text

    got = [f"- {name}: {text(m['chain'])}" for name, m in agents.items() if m.get("chain")]
    if not got:
        return []
    return [f"Where the chain broke: per failed episode, the first target subtask missed and how (stall: no new "
            f"furthest demo index for {STALL_STEPS} steps; regression: {REGRESS_STEPS}+ demo steps back; time: still "
            "advancing at the end; wrong object: a non-target object moved):", *got]


def log_evaluation(spec: EvaluationSpec, result: dict, episodes: dict, table: str, run_id: str | None) -> str:
    """Log into ``run_id`` (the fine-tuning run) or a new evaluation run; return the run id."""
    from mlflow.entities import Metric, Param, RunTag

    from lit_switch.registry.store import client, experiment_id, mark_failed

    c = client(spec.store)
    tags = {"task": result["task"], "task_sequence": ",".join(result["tasks"]), "kind": "evaluation",
            "agents": ",".join(result["agents"]), "demo_fingerprint": result["demo_fingerprint"],
            "preset": spec.preset, **{f"model.{r}": u for r, u in result["models"].items()}}
    own = run_id is None
    if own:
        exp = experiment_id(spec.store, spec.experiment)
        name = f"eval-{result['task']}-{result['demos']}demo-{'ft' if result['finetune_skills'] else 'frozen'}-{result['retrieval']}"
        run_id = c.create_run(exp, run_name=name, tags=tags).info.run_id
    params = {"eval.seeds": result["seeds"], "eval.task": result["task"], "eval.retrieval": result["retrieval"],
              "eval.arm_std": result["arm_std"], "eval.finetune_skills": result["finetune_skills"],
              "eval.start": result.get("start", "reset"), "eval.stream": result.get("stream", "evaluation"),
              "eval.replan_every": spec.agent.replan_every, "eval.sample_z": spec.agent.sample_z,
              "eval.cls_threshold": spec.agent.cls_threshold, "eval.alpha_mode": spec.agent.alpha_mode}
    for k, v in result.get("alpha", {}).items():
        params[f"eval.{k}.alpha"] = f"{v['used']:.6g}"
    metrics = [Metric(f"{a}.{k}", float(m[k]), 0, 0) for a, m in result["agents"].items() for k in METRICS]
    metrics += [Metric(f"{a}.chain.{mode.replace(' ', '_')}", float(m["chain"]["modes"].get(mode, 0)), 0, 0)
                for a, m in result["agents"].items() if m.get("chain") for mode in CHAIN_MODES]
    try:
        c.log_batch(run_id, metrics=metrics, params=[Param(k, str(v)) for k, v in params.items()],
                    tags=[RunTag(k, str(v)) for k, v in tags.items() if k != "kind"] if not own else [])  # a fine-tuning run stays kind=finetune
        c.log_dict(run_id, {k: v for k, v in result.items() if k != "run_id"}, "evaluation/results.json")
        c.log_text(run_id, table, "evaluation/table.md")
        from lit_switch.evaluation.charts import log_success_chart

        log_success_chart(c, run_id, result)
        if spec.traces:
            c.log_text(run_id, json.dumps(episodes), "evaluation/episodes.json")
    except BaseException as e:
        if own:
            mark_failed(c, run_id, e)
        raise
    if own:
        c.set_terminated(run_id, "FINISHED")
    return run_id


def log_videos(store: Store, size: tuple[int, int], run_id: str, filmed: dict) -> list[str]:
    """Render each kept episode (``size``: width, height) to ``evaluation/videos/<agent>-<seed>.mp4`` (+ a PNG still) in ``run_id``."""
    import sys
    import tempfile
    import time
    from pathlib import Path

    from PIL import Image

    from lit_switch.evaluation.video import render_frames, write_mp4
    from lit_switch.registry.store import client

    c = client(store)
    w, h = size
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for agent, eps in filmed.items():
            for e in eps:
                t0 = time.perf_counter()
                frames = render_frames(e.positions, e.to_dict(), width=w, height=h)
                mp4 = write_mp4(frames, Path(tmp) / f"{agent}-{e.seed}.mp4")
                still = Path(tmp) / f"{agent}-{e.seed}.png"
                Image.fromarray(frames[min(len(frames) - 1, len(frames) * 2 // 3)]).save(still)
                for f in (mp4, still):
                    c.log_artifact(run_id, str(f), "evaluation/videos")
                out.append(f"evaluation/videos/{mp4.name}")
                print(f"  video {agent} seed {e.seed}: {len(frames)} frames in {time.perf_counter() - t0:.0f} s",
                      file=sys.stderr)
    return out
