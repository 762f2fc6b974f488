"""Benchmark: training samples/s of the Lightning pipeline vs a bare PyTorch loop, per component.

For each of the five components, on the same data, net, optimiser and batch size:

- lightning: ``datamodule_for`` + ``build_component`` + the Trainer of ``lit-switch pretrain``
  (``stages.trainer.build_trainer``: checkpoint callback, MLFlowLogger into a temporary
  SQLite store, logging every ``trainer.log_every_n_steps``, the component's gradient clipping;
  progress bar off), batches drawn by the DataModule's sampler on the fly, ``trainer.steps_per_call``
  optimiser steps per Lightning training step (``components.chunking``);
- bare: a plain loop ``loss = module._shared_step(batch); zero_grad; backward; [clip]; step``
  over batches drawn beforehand and held in memory (no sampling, logging or callbacks): the
  baseline of the target;
- bare_sampled: the same loop drawing its batches from the DataModule's train loader a chunk at
  a time, as the Lightning side does: ``ratio_vs_sampled`` is Lightning's own overhead, the
  rest of the gap to ``bare`` is sampling on the fly.

Each side trains its own copy of the net from the same init on the same batch sequence (the
DataModule's), so all stay in the same numerical regime (see ``bare_loops``).

All are timed over the same number of optimiser steps after ``--warmup`` steps, in
alternating blocks of ``--block`` steps (the bare loops run between two Lightning blocks, from
a callback; warmup, block and steps are rounded up to whole chunks) so that all see the same
machine load, by process CPU time (``time.process_time``) and by wall time. Also timed: the sampler alone
(``dm.train_batch`` batches/s) against the rate Lightning consumes batches (target >= 10x),
and the peak resident memory (``resource.getrusage``). Prints a table and, as the LAST line, one
JSON object: name, value (Lightning samples/s, all components together), baseline (bare
samples/s), ratio, target (0.9), per-component ratios, sampler ratios, peak_rss_mib, and the
default preset's training time extrapolated from the measured Lightning rates.

    .venv/bin/python bench/training_throughput.py [--steps 400] [--data data/default] [--threads 2] \
        [trainer.steps_per_call=1]

Data: ``--data`` (a generated folder, D4RL or Minari file; its subtask_local split), else
``data/default`` if present, else a synthetic buffer of the default data's size.
"""

from __future__ import annotations

import argparse
import itertools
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
from lit_switch.stages.resolve import threads_of  # noqa: E402
from lit_switch.stages.trainer import build_trainer, make_logger, set_threads  # noqa: E402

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


class PairedTimer(L.Callback):
    """Times the Lightning fit in blocks of ``block`` steps and runs, between blocks, ``block``
    steps of each bare side (``sides``: name -> run(n steps)) on its own copy of the net, timed
    apart: all sides see the same machine load (other processes on a shared 2-core machine
    swing timings by 10x)."""

    def __init__(self, sides: dict, warmup: int, block: int) -> None:
        self.sides = sides
        self.warmup, self.block = warmup, block
        self.mark: tuple[float, float] | None = None
        self.times = {k: [0.0, 0.0] for k in ("lightning", *sides)}  # cpu, wall
        self.steps = 0

    def _now(self) -> tuple[float, float]:
        return time.process_time(), time.perf_counter()

    def _add(self, side: str, since: tuple[float, float]) -> None:
        now = self._now()
        self.times[side][0] += now[0] - since[0]
        self.times[side][1] += now[1] - since[1]

    def on_train_batch_start(self, trainer, *args) -> None:
        step = trainer.global_step
        if step < self.warmup or (step - self.warmup) % self.block:
            return
        if self.mark is not None:
            self._add("lightning", self.mark)
            self.steps += self.block
        else:  # the warm-up steps, untimed: every side then trains on the same batches as Lightning
            for run in self.sides.values():
                run(self.warmup)
        for side, run in self.sides.items():
            t0 = self._now()
            run(self.block)
            self._add(side, t0)
        self.mark = self._now()

    def on_train_end(self, trainer, *args) -> None:
        if self.mark is not None and (trainer.global_step - self.warmup) % self.block == 0:
            self._add("lightning", self.mark)
            self.steps += self.block


def _optimizer(module: L.LightningModule) -> torch.optim.Optimizer:
    opt = module.configure_optimizers()
    if isinstance(opt, dict):
        opt = opt["optimizer"]
    if isinstance(opt, list | tuple):
        opt = opt[0]
    return opt


def _batch_stream(dm):
    """The DataModule's own training batches, one by one, pass after pass (the Lightning side's sequence)."""
    loader = dm.train_dataloader()
    while True:
        for item in loader:
            yield from ([item] if isinstance(item, dict) else item)


def bare_fit(name: str, cfg, dm) -> tuple[L.LightningModule, object]:
    """(model, step(batch)): the component ``name`` from init seed 0 and one bare optimiser step
    of it (loss, zero_grad, backward, the component's gradient clipping, step)."""
    clip = cfg[name].get("grad_clip", None)
    L.seed_everything(0, verbose=False)
    model = build_component(name, cfg, dm)
    model.train()
    opt = _optimizer(model)

    def step(batch) -> None:
        loss, _ = model._shared_step(batch, "train")
        opt.zero_grad(set_to_none=True)
        loss.backward()
        if clip:
            torch.nn.utils.clip_grad_norm_(model.parameters(), float(clip))
        opt.step()

    return model, step


def bare_loops(name: str, cfg, dm, n_steps: int) -> dict:
    """The bare PyTorch loop (same net class, init seed, optimiser, batch size and gradient
    clipping) as run(n steps), twice, each on its own copy of the net fed the Lightning side's
    batch sequence (so all three copies train alike: distance slows down 4x once its gradients
    go denormal, earlier on a few batches cycled): ``bare`` on the ``n_steps`` batches drawn
    beforehand and held in memory, ``bare_sampled`` drawing them from the DataModule's train
    loader a chunk at a time, as the Lightning side does (what sampling on the fly costs)."""
    held = list(itertools.islice(_batch_stream(dm), n_steps))
    fly = _batch_stream(dm)
    (_, step_held), (_, step_fly) = bare_fit(name, cfg, dm), bare_fit(name, cfg, dm)
    i = [0]

    def bare(n: int) -> None:
        for _ in range(n):
            step_held(held[i[0] % len(held)])
            i[0] += 1

    def bare_sampled(n: int) -> None:
        for _ in range(n):
            step_fly(next(fly))

    return {"bare": bare, "bare_sampled": bare_sampled}


def _whole(n: int, k: int) -> int:
    return -(-n // k) * k


def run_pair(name: str, cfg, dm, steps: int, warmup: int, block: int, store: Path) -> dict:
    """The Lightning fit of ``name`` with the bare loop interleaved in blocks (PairedTimer);
    block boundaries on chunk boundaries (``dm.steps_per_call``)."""
    k = dm.steps_per_call
    warmup, block = _whole(warmup, k), _whole(block, k)
    steps = _whole(steps, block)
    timer = PairedTimer(bare_loops(name, cfg, dm, warmup + steps), warmup, block)
    L.seed_everything(0, verbose=False)
    model = build_component(name, cfg, dm)
    cfg[name].max_steps = warmup + steps
    logger = make_logger(cfg, f"sqlite:///{store / 'mlflow.db'}", None, run_name=f"bench-{name}", tags={})
    trainer = build_trainer(cfg, name, store / "ckpt" / name, logger, [timer])
    trainer.fit(model, datamodule=dm)
    bs, n = dm.batch_size, timer.steps
    (lc, lw), (bc, bw), (sc, _) = timer.times["lightning"], timer.times["bare"], timer.times["bare_sampled"]
    return {"steps": n, "batch_size": bs, "lightning_sps": bs * n / lc, "bare_sps": bs * n / bc,
            "bare_sampled_sps": bs * n / sc, "lightning_sps_wall": bs * n / lw, "bare_sps_wall": bs * n / bw,
            "steps_per_s": n / lc, "steps_per_call": k}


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
    ap.add_argument("--steps", type=int, default=400, help="timed optimiser steps per side")
    ap.add_argument("--warmup", type=int, default=20, help="untimed steps first")
    ap.add_argument("--block", type=int, default=20, help="steps per timed block (the sides alternate)")
    ap.add_argument("--data", default=None, help="dataset (default: data/default, else synthetic)")
    ap.add_argument("--threads", type=int, default=None, help="torch threads (default: trainer.num_threads)")
    ap.add_argument("--components", default=",".join(COMPONENTS))
    ap.add_argument("overrides", nargs="*", help="config overrides (default preset)")
    args = ap.parse_args()
    warnings.filterwarnings("ignore")
    import logging

    logging.getLogger("lightning.pytorch").setLevel(logging.ERROR)
    cfg = load_config(["preset=default", "trainer.progress_bar=false", *args.overrides])
    if args.threads is not None:
        cfg.trainer.num_threads = args.threads
    threads = int(cfg.trainer.num_threads)
    set_threads(threads_of(cfg))  # as every stage: the threads and trainer.flush_denormal
    trajs, source = load_data(args.data)
    names = args.components.split(",")
    default_steps = {n: cfg[n].max_steps for n in names}
    rows, total = {}, {"l": 0.0, "b": 0.0, "n": 0.0}
    with tempfile.TemporaryDirectory() as tmp:
        store = Path(tmp)
        for name in names:
            dm = datamodule_for(name, cfg, trajs)  # built once: its sampler state is per-iterator
            r = run_pair(name, cfg, dm, args.steps, args.warmup, args.block, store)
            sampler = run_sampler(dm, 200)
            rows[name] = {"lightning_sps": round(r["lightning_sps"], 1), "bare_sps": round(r["bare_sps"], 1),
                          "ratio": round(r["lightning_sps"] / r["bare_sps"], 3),
                          "ratio_wall": round(r["lightning_sps_wall"] / r["bare_sps_wall"], 3),
                          "bare_sampled_sps": round(r["bare_sampled_sps"], 1),
                          "ratio_vs_sampled": round(r["lightning_sps"] / r["bare_sampled_sps"], 3),
                          "batch_size": r["batch_size"], "steps": r["steps"], "steps_per_call": r["steps_per_call"],
                          "sampler_batches_s": round(sampler, 1),
                          "consumed_batches_s": round(r["steps_per_s"], 1),
                          "sampler_ratio": round(sampler / r["steps_per_s"], 1),
                          "default_preset_min": round(int(default_steps[name]) / r["steps_per_s"] / 60, 1)}
            n = r["batch_size"] * r["steps"]
            total["n"] += n
            total["l"] += n / r["lightning_sps"]
            total["b"] += n / r["bare_sps"]
            print(f"{name:10s} k={r['steps_per_call']:<3d} lightning {rows[name]['lightning_sps']:9.1f} samples/s  bare {rows[name]['bare_sps']:9.1f}"
                  f"  ratio {rows[name]['ratio']:.3f} (wall {rows[name]['ratio_wall']:.3f};"
                  f" vs bare+sampler {rows[name]['ratio_vs_sampled']:.3f})"
                  f"  sampler {sampler:8.1f} batches/s = {rows[name]['sampler_ratio']:.1f}x consumption", flush=True)
    value, baseline = total["n"] / total["l"], total["n"] / total["b"]
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    out = {"name": "training_throughput", "value": round(value, 1), "baseline": round(baseline, 1),
           "ratio": round(value / baseline, 3), "target": TARGET, "unit": "samples/s (CPU time)",
           "min_ratio": min(r["ratio"] for r in rows.values()),
           "ratios": {k: r["ratio"] for k, r in rows.items()},
           "ratios_vs_sampled": {k: r["ratio_vs_sampled"] for k, r in rows.items()},
           "sampler_ratios": {k: r["sampler_ratio"] for k, r in rows.items()}, "sampler_target": SAMPLER_TARGET,
           "components": rows,
           "default_preset_train_min": round(sum(r["default_preset_min"] for r in rows.values()), 1),
           "peak_rss_mib": round(peak, 1), "threads": threads, "steps": args.steps,
           "flush_denormal": bool(cfg.trainer.flush_denormal),
           "steps_per_call": int(cfg.trainer.steps_per_call),
           "data": source, "episodes": len(trajs)}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
