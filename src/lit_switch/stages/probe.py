"""The probe stage (``lit-switch probe task=... agents=[...] trials=N --json``): the closed-loop probe of every subtask.

The registered versions are those ``lit-switch evaluate`` would use (the fine-tuned alias where
registered); the agents imitate the first target demo from its own recorded states shortly
before each subtask (``evaluation.probe``), on the development seed stream. One MLflow run in
``probe.experiment`` holds the table (``probe/table.md``), the numbers (``probe/probe.json``)
and the heat map (``probe/probe.png``); the last line printed with ``--json`` is
``{"task", "trials", "agents": {agent: {subtask: {"success_rate", "success_ci95", "trials"}}}, ...}``.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from lit_switch.specs.stages import ProbeSpec
from lit_switch.stages.trainer import set_threads


def log_probe(spec: ProbeSpec, result: dict) -> str:
    """One run of ``probe.experiment``: params, ``<agent>.<subtask>.success_rate`` metrics, artifacts."""
    from mlflow.entities import Metric, Param

    from lit_switch.evaluation.probe import format_probe, plot_probe
    from lit_switch.registry.store import client, experiment_id, mark_failed

    store = spec.evaluation.store
    c = client(store)
    exp = experiment_id(store, spec.experiment)
    tags = {"task": result["task"], "kind": "probe", "preset": spec.evaluation.preset,
            **{f"model.{r}": u for r, u in result["models"].items()}}
    run_id = c.create_run(exp, run_name=f"probe-{result['task']}-{result['demos']}demo", tags=tags).info.run_id
    try:
        params = {"probe.trials": result["trials"], "probe.arm_std": result["arm_std"], "probe.seed": spec.seed,
                  "probe.lead": spec.lead, "probe.mode": spec.mode, "probe.budget_factor": spec.budget_factor,
                  "probe.min_budget": spec.min_budget, "probe.retrieval": spec.evaluation.agent.metric}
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


def run_probe_stage(spec: ProbeSpec) -> dict:
    """Run the probe of the spec's task for its agents and diagnostic rows; print the table and log it."""
    from lit_switch.agents.build import build_agent
    from lit_switch.data.store import crop_windows
    from lit_switch.evaluation.assemble import assemble, resolve_uris
    from lit_switch.evaluation.probe import format_probe, probe_starts, run_probe
    from lit_switch.stages.inputs import read_inputs

    set_threads(spec.threads)
    ev = spec.evaluation
    uris = resolve_uris(ev.models, ev.roles)  # missing models fail first
    inputs = read_inputs(spec.inputs)
    demo, tasks = inputs.demos[0], ev.tasks
    windows = crop_windows(inputs.folder) if inputs.folder.exists() else None
    starts = probe_starts(demo, tasks, windows, spec.lead, spec.budget_factor, spec.min_budget, spec.mode)
    models, alphas, view = assemble(ev, uris, demo, inputs.offline)
    used = {k: v["used"] for k, v in alphas.items()}
    agents = {n: build_agent(n, models, ev.agent, used, view) for n in ev.agents}
    t0 = time.perf_counter()
    cells = run_probe(agents, demo, tasks, starts, trials=spec.trials, seed=spec.seed, arm_std=spec.arm_std,
                      workers=ev.workers, block=spec.block)
    result = {"task": ev.task_name, "tasks": list(tasks), "trials": spec.trials, "arm_std": spec.arm_std, "mode": spec.mode,
              "agents": cells, "starts": [s.__dict__ for s in starts], "models": uris, "alpha": alphas,
              "demos": spec.inputs.demos, "exact_states": demo.sim_state is not None,
              "wall_s": round(time.perf_counter() - t0, 1)}
    result["run_id"] = log_probe(spec, result)
    print(format_probe(result))
    print(f"logged to MLflow run {result['run_id']} ({result['wall_s']} s of episodes)", file=sys.stderr)
    return result


def summary_json(result: dict) -> dict:
    """The last-line JSON of a probe result."""
    return {"task": result["task"], "trials": result["trials"], "run_id": result["run_id"],
            "agents": {a: {s: {k: v[k] for k in ("success_rate", "success_ci95", "trials")} for s, v in c.items()}
                       for a, c in result["agents"].items()}}
