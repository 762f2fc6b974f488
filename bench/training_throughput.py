"""Benchmark: training samples/s of the Lightning pipeline vs a bare PyTorch loop, per component.

For each of the five components, on the same data, net, optimiser and batch size:

- lightning: ``datamodule_for`` + ``build_component`` + the Trainer of ``lit-switch pretrain``
  (``pipelines.trainer.build_trainer``: checkpoint callback, MLFlowLogger into a temporary
  SQLite store, logging every ``trainer.log_every_n_steps``; progress bar off), batches drawn
  by the DataModule's sampler on the fly;
- bare: a plain loop ``loss = module._shared_step(batch); zero_grad; backward; step`` over
  batches drawn beforehand and held in memory (no sampling, logging or callbacks).

Both are timed over the same number of optimiser steps after ``--warmup`` steps, by process
CPU time (``time.process_time``; a busy machine slows both sides alike) and by wall time, and
alternated ``--repeats`` times (best of each kept). Also timed: the sampler alone
(``dm.train_batch`` batches/s) against the rate Lightning consumes batches (target >= 10x),
and the peak resident memory (``resource.getrusage``). Prints a table and, as the LAST line, one
JSON object: name, value (Lightning samples/s, all components together), baseline (bare
samples/s), ratio, target (0.9), per-component ratios, sampler ratios, peak_rss_mib.

    .venv/bin/python bench/training_throughput.py [--steps 300] [--data data/default] [--threads 2]

Data: ``--data`` (a generated folder, D4RL or Minari file; its subtask_local split), else
``data/default`` if present, else a synthetic buffer of the default data's size.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import tempfile
import time
import warnings
from pathlib import Path

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")
os.environ.setdefault("MLFLOW_ENABLE_ARTIFACTS_PROGRESS_BAR", "false")

import lightning as L  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402

from lit_switch.components import COMPONENTS, build_component, datamodule_for  # noqa: E402
from lit_switch.config import load_config, project_root  # noqa: E402
from lit_switch.data.trajectory import Trajectory  # noqa: E402
from lit_switch.kitchen.tasks import SUBTASKS  # noqa: E402
from lit_switch.pipelines.trainer import build_trainer, make_logger  # noqa: E402

TARGET = 0.9
SAMPLER_TARGET = 10.0


def synthetic(episodes: int = 2400, length: int = 60, seed: int = 0) -> list[Trajectory]:
    """Random-walk crops of roughly the default subtask_local size (episodes x length steps)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(episodes):
        obs = np.cumsum(rng.normal(scale=0.02, size=(length + 1, 59)), 0).astype(np.float32)
        out.append(Trajectory(observations=obs, actions=np.tanh(rng.normal(size=(length, 9))).astype(np.float32),
                              rewards=np.zeros(length, np.float32),
                              completions=np.zeros((length, len(SUBTASKS)), bool),
                              object_state=obs[:, 18:39].copy(), tasks=(SUBTASKS[0],)))
    return out


def load_data(path: str | None) -> tuple[list[Trajectory], str]:
    from lit_switch.data.store import load_split

    p = Path(path) if path else project_root() / "data" / "default"
    if path or (p / "manifest.json").is_file():
        return load_split(p, "subtask_local"), str(p)
    return synthetic(), "synthetic (2400 x 60 steps)"


class StepTimer(L.Callback):
    """CPU and wall time of training steps warmup..end (batch fetch included: the pipeline)."""

    def __init__(self, warmup: int) -> None:
        self.warmup = warmup
        self.t0: tuple[float, float] | None = None
        self.t1: tuple[float, float] | None = None

    def on_train_batch_start(self, trainer, *args) -> None:
        if trainer.global_step == self.warmup and self.t0 is None:
            self.t0 = (time.process_time(), time.perf_counter())

    def on_train_end(self, trainer, *args) -> None:
        self.t1 = (time.process_time(), time.perf_counter())


def _optimizer(module: L.LightningModule) -> torch.optim.Optimizer:
    opt = module.configure_optimizers()
    if isinstance(opt, dict):
        opt = opt["optimizer"]
    if isinstance(opt, list | tuple):
        opt = opt[0]
    return opt


def run_lightning(name: str, cfg, dm, steps: int, warmup: int, store: Path) -> dict:
    L.seed_everything(0, verbose=False)
    model = build_component(name, cfg, dm)
    cfg[name].max_steps = warmup + steps
    timer = StepTimer(warmup)
    logger = make_logger(cfg, f"sqlite:///{store / 'mlflow.db'}", None, run_name=f"bench-{name}", tags={})
    trainer = build_trainer(cfg, name, store / "ckpt" / name, logger, [timer])
    trainer.fit(model, datamodule=dm)
    cpu, wall = timer.t1[0] - timer.t0[0], timer.t1[1] - timer.t0[1]
    bs = dm.batch_size
    return {"cpu_s": cpu, "wall_s": wall, "sps": bs * steps / cpu, "sps_wall": bs * steps / wall,
            "steps_per_s": steps / cpu, "batch_size": bs}


def run_bare(name: str, cfg, dm, steps: int, warmup: int) -> dict:
    L.seed_everything(0, verbose=False)
    model = build_component(name, cfg, dm)
    model.train()
    opt = _optimizer(model)
    rng = np.random.default_rng(0)
    batches = [dm.train_batch(rng) for _ in range(min(50, steps))]  # in memory before timing
    t0 = None
    for i in range(warmup + steps):
        if i == warmup:
            t0 = (time.process_time(), time.perf_counter())
        loss, _ = model._shared_step(batches[i % len(batches)], "train")
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
    cpu, wall = time.process_time() - t0[0], time.perf_counter() - t0[1]
    bs = dm.batch_size
    return {"cpu_s": cpu, "wall_s": wall, "sps": bs * steps / cpu, "sps_wall": bs * steps / wall}


def run_sampler(dm, n: int) -> float:
    """Batches/s of the DataModule's sampler alone (CPU time)."""
    rng = np.random.default_rng(0)
    dm.train_batch(rng)
    t0 = time.process_time()
    for _ in range(n):
        dm.train_batch(rng)
    return n / (time.process_time() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200, help="timed optimiser steps per side")
    ap.add_argument("--warmup", type=int, default=20, help="untimed steps first")
    ap.add_argument("--repeats", type=int, default=2, help="alternations of bare and Lightning (best kept)")
    ap.add_argument("--data", default=None, help="dataset (default: data/default, else synthetic)")
    ap.add_argument("--threads", type=int, default=None, help="torch threads (default: trainer.num_threads)")
    ap.add_argument("--components", default=",".join(COMPONENTS))
    ap.add_argument("overrides", nargs="*", help="config overrides (default preset)")
    args = ap.parse_args()
    warnings.filterwarnings("ignore")
    import logging

    logging.getLogger("lightning.pytorch").setLevel(logging.ERROR)
    cfg = load_config(["preset=default", "trainer.progress_bar=false", *args.overrides])
    threads = args.threads if args.threads is not None else int(cfg.trainer.num_threads)
    if threads > 0:
        torch.set_num_threads(threads)
    trajs, source = load_data(args.data)
    names = args.components.split(",")
    rows, total = {}, {"l": 0.0, "b": 0.0, "n": 0.0}
    with tempfile.TemporaryDirectory() as tmp:
        store = Path(tmp)
        for name in names:
            dm = datamodule_for(name, cfg, trajs)  # built once: its sampler state is per-iterator
            best_l, best_b = None, None
            for _ in range(args.repeats):
                b = run_bare(name, cfg, dm, args.steps, args.warmup)
                lt = run_lightning(name, cfg, dm, args.steps, args.warmup, store)
                best_b = b if best_b is None or b["sps"] > best_b["sps"] else best_b
                best_l = lt if best_l is None or lt["sps"] > best_l["sps"] else best_l
            sampler = run_sampler(dm, 200)
            rows[name] = {"lightning_sps": round(best_l["sps"], 1), "bare_sps": round(best_b["sps"], 1),
                          "ratio": round(best_l["sps"] / best_b["sps"], 3),
                          "ratio_wall": round(best_l["sps_wall"] / best_b["sps_wall"], 3),
                          "batch_size": best_l["batch_size"],
                          "sampler_batches_s": round(sampler, 1),
                          "consumed_batches_s": round(best_l["steps_per_s"], 1),
                          "sampler_ratio": round(sampler / best_l["steps_per_s"], 1)}
            n = best_l["batch_size"] * args.steps
            total["n"] += n
            total["l"] += n / best_l["sps"]
            total["b"] += n / best_b["sps"]
            print(f"{name:10s} lightning {rows[name]['lightning_sps']:9.1f} samples/s  bare {rows[name]['bare_sps']:9.1f}"
                  f"  ratio {rows[name]['ratio']:.3f} (wall {rows[name]['ratio_wall']:.3f})"
                  f"  sampler {sampler:8.1f} batches/s = {rows[name]['sampler_ratio']:.1f}x consumption", flush=True)
    value, baseline = total["n"] / total["l"], total["n"] / total["b"]
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    out = {"name": "training_throughput", "value": round(value, 1), "baseline": round(baseline, 1),
           "ratio": round(value / baseline, 3), "target": TARGET, "unit": "samples/s (CPU time)",
           "min_ratio": min(r["ratio"] for r in rows.values()),
           "ratios": {k: r["ratio"] for k, r in rows.items()},
           "sampler_ratios": {k: r["sampler_ratio"] for k, r in rows.items()}, "sampler_target": SAMPLER_TARGET,
           "components": rows, "peak_rss_mib": round(peak, 1), "threads": threads, "steps": args.steps,
           "data": source, "episodes": len(trajs)}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
