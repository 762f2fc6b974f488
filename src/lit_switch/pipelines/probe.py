"""``lit-switch probe task=... agents=[...] trials=N --json``: the closed-loop probe of every subtask.

The registered versions are those ``lit-switch evaluate`` would use (the fine-tuned alias where
registered); the agents imitate the first target demo from its own recorded states shortly
before each subtask (``evaluation.probe``), on the development seed stream. One MLflow run in
``probe.experiment`` holds the table (``probe/table.md``), the numbers (``probe/probe.json``)
and the heat map (``probe/probe.png``); the last line printed with ``--json`` is
``{"task", "trials", "agents": {agent: {subtask: {"success_rate", "success_ci95", "trials"}}}, ...}``.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from lit_switch.errors import UserError
from lit_switch.pipelines.trainer import set_threads


def probe_agents(cfg: DictConfig) -> list[str]:
    """``agents`` plus the diagnostic rows ``probe.diagnostics`` (each once, in order)."""
    from lit_switch.agents.build import check_agents

    return check_agents(list(dict.fromkeys([*map(str, cfg.agents), *map(str, cfg.probe.diagnostics)])))


def check(cfg: DictConfig) -> None:
    p = cfg.probe
    checks = [(int(cfg.trials) >= 1, f"trials={cfg.trials}: run at least 1 episode per agent and subtask"),
              (float(p.arm_std) >= 0, f"probe.arm_std={p.arm_std}: must be >= 0 (rad)"),
              (int(p.lead) >= 0, f"probe.lead={p.lead}: must be >= 0 (steps)"),
              (float(p.budget_factor) > 0, f"probe.budget_factor={p.budget_factor}: must be > 0"),
              (int(p.min_budget) >= 1, f"probe.min_budget={p.min_budget}: must be >= 1 (steps)"),
              (int(p.block) >= 1, f"probe.block={p.block}: must be >= 1 (trials per block)")]
    for ok, msg in checks:
        if not ok:
            raise UserError(msg)


def log_probe(cfg: DictConfig, result: dict) -> str:
    """One run of ``probe.experiment``: params, ``<agent>.<subtask>.success_rate`` metrics, artifacts."""
    from mlflow.entities import Metric, Param

    from lit_switch.evaluation.probe import format_probe, plot_probe
    from lit_switch.registry.store import client, experiment_id, mark_failed

    c = client(cfg)
    exp = experiment_id(cfg, str(cfg.probe.experiment))
    tags = {"task": result["task"], "kind": "probe", "preset": str(cfg.preset),
            **{f"model.{r}": u for r, u in result["models"].items()}}
    run_id = c.create_run(exp, run_name=f"probe-{result['task']}-{result['demos']}demo", tags=tags).info.run_id
    try:
        params = {"probe.trials": result["trials"], "probe.arm_std": result["arm_std"], "probe.seed": cfg.probe.seed,
                  "probe.lead": cfg.probe.lead, "probe.budget_factor": cfg.probe.budget_factor,
                  "probe.min_budget": cfg.probe.min_budget, "probe.retrieval": cfg.retrieval.metric}
        metrics = [Metric(f"{a}.{s.replace(' ', '_')}.success_rate", float(v["success_rate"]), 0, 0)
                   for a, cells in result["agents"].items() for s, v in cells.items()]
        c.log_batch(run_id, metrics=metrics, params=[Param(k, str(v)) for k, v in params.items()])
        c.log_dict(run_id, {k: v for k, v in result.items() if k != "run_id"}, "probe/probe.json")
        c.log_text(run_id, format_probe(result), "probe/table.md")
        with tempfile.TemporaryDirectory() as tmp:
            png = Path(tmp) / "probe.png"
            plot_probe(result, png)
            c.log_artifact(run_id, str(png), "probe")
    except BaseException as e:
        mark_failed(c, run_id, e)
        raise
    c.set_terminated(run_id, "FINISHED")
    return run_id


def probe(cfg: DictConfig, as_json: bool = False) -> dict:
    """Run the probe of ``cfg.task`` for ``agents`` + ``probe.diagnostics``; print and log it."""
    from lit_switch.agents.build import build_agent, roles_of
    from lit_switch.data.store import crop_windows
    from lit_switch.evaluation.assemble import resolve_uris
    from lit_switch.evaluation.callback import EvaluationCallback, check_settings
    from lit_switch.evaluation.probe import format_probe, probe_starts, run_probe
    from lit_switch.kitchen.tasks import resolve_task
    from lit_switch.pipelines.finetune import prepare
    from lit_switch.pipelines.generate import output_dir

    set_threads(cfg)
    check(cfg)
    names = probe_agents(cfg)
    cfg = OmegaConf.merge(cfg, {"agents": names})
    check_settings(cfg)
    resolve_uris(cfg, resolve_task(cfg.task)[0], roles_of(names, str(cfg.retrieval.metric)))  # missing models fail first
    name, tasks, offline, _, demos = prepare(cfg)
    demo = demos[0]
    folder = output_dir(cfg)
    windows = crop_windows(folder) if folder.exists() else None
    starts = probe_starts(demo, tasks, windows, int(cfg.probe.lead), float(cfg.probe.budget_factor),
                          int(cfg.probe.min_budget))
    cb = EvaluationCallback(cfg, name, tasks, demo, offline)
    uris, models, alphas, view = cb.models()
    used = {k: v["used"] for k, v in alphas.items()}
    agents = {n: build_agent(n, models, cfg, used, view) for n in names}
    t0 = time.perf_counter()
    cells = run_probe(agents, demo, tasks, starts, trials=int(cfg.trials), seed=int(cfg.probe.seed),
                      arm_std=float(cfg.probe.arm_std), workers=int(cfg.evaluate.workers),
                      block=int(cfg.probe.block))
    result = {"task": name, "tasks": list(tasks), "trials": int(cfg.trials), "arm_std": float(cfg.probe.arm_std),
              "agents": cells, "starts": [s.__dict__ for s in starts], "models": uris, "alpha": alphas,
              "demos": int(cfg.demos), "exact_states": demo.sim_state is not None,
              "wall_s": round(time.perf_counter() - t0, 1)}
    result["run_id"] = log_probe(cfg, result)
    print(format_probe(result))
    print(f"logged to MLflow run {result['run_id']} ({result['wall_s']} s of episodes)", file=sys.stderr)
    if as_json:
        print(json.dumps({"task": name, "trials": result["trials"], "run_id": result["run_id"],
                          "agents": {a: {s: {k: v[k] for k in ("success_rate", "success_ci95", "trials")}
                                         for s, v in c.items()} for a, c in cells.items()}}))
    return result
