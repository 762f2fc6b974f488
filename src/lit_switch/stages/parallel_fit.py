"""Fitting independent components side by side: one process per group, ``workers`` groups.

The five components share nothing while they train (each reads the same offline data and
writes its own MLflow run and version), so ``lit-switch pretrain`` splits them over ``workers``
processes (0 = all cores), longest first onto the least loaded process (``COST_MS`` x steps):
on 2 cores the skill VAE fits on one while the other four fit on the other. Each fit seeds
itself (``train_one`` calls ``seed_everything(cfg.seed)``) and runs on ``trainer.num_threads``
threads, so the weights are those of the sequential run (tests/test_parallel_fit.py).

A failed fit in one process stops the others (SIGTERM: their runs are marked FAILED and keep
their checkpoints, so ``resume=true`` continues them); Ctrl-C or SIGTERM to the parent is
passed on the same way.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from collections.abc import Callable

from omegaconf import DictConfig, OmegaConf

from lit_switch.child_process import adopt, context, outcome, raise_failure, terminate

# ms per optimiser step on one CPU thread, default batch sizes (docs/training.md): the plan's weights
COST_MS = {"skill_vae": 48.0, "distance": 23.0, "gcbc": 8.0, "bc": 9.0, "classifier": 9.0}


def worker_count(cfg: DictConfig) -> int:
    n = int(cfg.workers)
    return n if n > 0 else (os.cpu_count() or 1)


def plan_groups(cfg: DictConfig, names: list[str]) -> list[list[str]]:
    """Components per process (each group in the order of ``names``); one group = sequential.

    Sequential under DDP (``trainer.devices`` > 1 or several nodes: Lightning launches the
    processes itself), with ``workers=1``, or for a single component.
    """
    w = min(worker_count(cfg), len(names))
    ddp = int(cfg.trainer.devices) > 1 or int(cfg.trainer.num_nodes) > 1 or "ddp" in str(cfg.trainer.strategy)
    if w <= 1 or ddp:
        return [list(names)]
    cost = {n: COST_MS.get(n, 10.0) * int(cfg[n].max_steps) for n in names}
    loads, groups = [0.0] * w, [[] for _ in range(w)]
    for n in sorted(names, key=lambda n: -cost[n]):
        i = loads.index(min(loads))
        groups[i].append(n)
        loads[i] += cost[n]
    order = {n: i for i, n in enumerate(names)}
    return [sorted(g, key=order.get) for g in groups if g]


def fit_groups(cfg: DictConfig, names: list[str], trajs: list, data_tags: dict, fit: Callable) -> list[dict]:
    """Fit ``names`` one after another in this process: ``fit(cfg, name, trajs, data_tags)`` each."""
    return [fit(cfg, n, trajs, data_tags) for n in names]


def _child(ctx: dict, cfg_yaml: str, names: list[str], conn, load: Callable, fit: Callable) -> None:
    """One process: load the data, fit its components, report each result (or the error) on ``conn``."""
    from lit_switch.signals import unwinding
    from lit_switch.stages.resolve import threads_of
    from lit_switch.stages.trainer import set_threads
    from lit_switch.terminal import configure, verbose

    adopt(ctx)
    configure(verbose())

    def fit_all() -> None:
        cfg = OmegaConf.create(cfg_yaml)
        set_threads(threads_of(cfg))
        trajs, data_tags = load(cfg)
        for n in names:
            conn.send(("done", fit(cfg, n, trajs, data_tags)))

    with unwinding():
        try:
            kind, payload = outcome(fit_all)
            if kind != "done":
                conn.send((kind, payload))
        finally:
            conn.close()


def run_groups(cfg: DictConfig, groups: list[list[str]], load: Callable, fit: Callable) -> dict[str, dict]:
    """Fit every group in its own process; {component: ``fit``'s result}.

    ``load(cfg) -> (trajs, data_tags)`` and ``fit(cfg, name, trajs, data_tags)`` are the caller's
    (stages/pretrain.py: ``load_dataset``, ``train_one``), module-level functions that each
    process receives by reference, so this module imports nothing of the pipeline that uses it."""
    ctx = mp.get_context("forkserver")
    cfg_yaml = OmegaConf.to_yaml(OmegaConf.merge(cfg, {"trainer": {"progress_bar": False}}))
    procs, conns = [], []
    print(f"pretraining in {len(groups)} processes: " + " | ".join(", ".join(g) for g in groups))
    for g in groups:
        parent, child = ctx.Pipe(duplex=False)
        p = ctx.Process(target=_child, args=(context(), cfg_yaml, g, child, load, fit), daemon=False)
        p.start()
        child.close()
        procs.append(p)
        conns.append(parent)
    results: dict[str, dict] = {}
    failure: tuple[str, str] | None = None
    try:
        pending = list(conns)
        while pending:
            for c in mp.connection.wait(pending):
                try:
                    kind, payload = c.recv()
                except EOFError:
                    pending.remove(c)
                    continue
                if kind == "done":
                    results[payload["component"]] = payload
                elif failure is None:
                    failure = (kind, payload)
                    terminate(procs)
        for p in procs:
            p.join()
    except BaseException:
        terminate(procs)
        for p in procs:
            p.join(timeout=60)
        raise
    if failure is not None:
        raise_failure(*failure, "a pretraining process")
    missing = [n for g in groups for n in g if n not in results]
    if missing:
        raise RuntimeError(f"pretraining processes ended without fitting {', '.join(missing)} (exit codes "
                           f"{[p.exitcode for p in procs]}): rerun with resume=true")
    return results
