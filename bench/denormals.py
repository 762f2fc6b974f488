"""Benchmark: the distance net's fit with denormal gradients flushed to zero vs as torch computes them.

Why: the distance net's training steps get several times slower once the fit has gone a hundred
steps or so. Its InfoNCE softmax over the (B, B) bilinear-critic logits then spans more than
87 nats, so many of its probabilities underflow into float32 denormals (|x| < 1.18e-38), and the
CPU computes with those (the loss's backward, softmax - one-hot) in slow microcode. The weights'
gradients themselves stay normal. ``torch.set_flush_denormal(True)`` (``trainer.flush_denormal``)
makes such values zero.

Two bare copies of the component (``training_throughput.bare_fit``: same init seed, optimiser
and clipping) train on the same batches, the DataModule's own training sequence as
``lit-switch pretrain`` draws it, alternating in blocks of ``--block`` steps: one with flushing
off, one with it on (the flag is switched between blocks), so both see the same machine load;
timed by CPU time. Per block: ms per step of each, and where the unflushed copy has denormals
(its weights' gradients, its embeddings, the InfoNCE softmax of its critic). At the end, what flushing changes in the result: each copy's
validation loss (the DataModule's fixed validation batches), the largest difference of the two
copies' embeddings h(s), and, where the data has target demos, each copy's learned look-up error
(``scripts/check_pretrained.py``'s ``lookup_err_learned``: for every state of a task's second
demo the nearest state of its first demo under d, the error in task progress, mean over tasks).

Prints a table and, as the LAST line, one JSON object: name, value (steps/s flushed), baseline
(steps/s unflushed), ratio, target (1.0: flushing must not be slower), per-block figures, the
validation losses, embedding difference and look-up errors.

    .venv/bin/python bench/denormals.py [--data DIR] [--steps 600] [--block 50] [key=value ...]
"""

from __future__ import annotations

import argparse
import itertools
import json
import time
import warnings
from pathlib import Path

import numpy as np
import torch
from training_throughput import _batch_stream, bare_fit, load_data

from lit_switch.components import datamodule_for
from lit_switch.config import load_config
from lit_switch.data.trajectory import state_view
from lit_switch.kitchen.tasks import TARGET_TASKS

TARGET = 1.0
TINY = torch.finfo(torch.float32).tiny


def share(x: torch.Tensor) -> float:
    """Share of the entries of ``x`` that are float32 denormals (nonzero, below ``TINY``)."""
    a = x.detach().abs()
    return float(((a > 0) & (a < TINY)).float().mean())


@torch.no_grad()
def denormal_sources(model, batch) -> dict[str, float]:
    """Where the denormals are, on one batch (unflushed): the weights' gradients (as the last step
    left them), the embeddings, and the InfoNCE softmax over the (B, B) critic logits, whose
    backward (softmax - one-hot) computes with them."""
    za = model.encoder(model.normalize(batch["anchor"]))
    zp = model.encoder(model.normalize(batch["positive"]))
    grads = torch.cat([p.grad.flatten() for p in model.parameters() if p.grad is not None])
    return {"gradients": share(grads), "embeddings": share(torch.cat([za, zp])),
            "softmax": share(torch.softmax(model.critic(za, zp), -1))}


@torch.no_grad()
def val_loss(model, dm) -> float:
    model.eval()
    losses = [float(model._shared_step(b, "val")[0]) for item in dm.val_dataloader()
              for b in ([item] if isinstance(item, dict) else item)]
    model.train()
    return float(np.mean(losses))


@torch.no_grad()
def lookup_error(model, demos: dict[str, list], view: str) -> float | None:
    """Mean over tasks of check_pretrained.py's learned look-up error (None without 2 demos a task)."""
    errs = []
    for pair in demos.values():
        if len(pair) < 2:
            continue
        s0, s1 = (torch.as_tensor(state_view(d.observations, view, has_velocities=d.has_velocities))[:-1]
                  for d in pair[:2])
        nearest = torch.cdist(model.embed(s1), model.embed(s0)).argmin(1).numpy()
        errs.append(float(np.abs(nearest / len(s0) - np.arange(len(s1)) / len(s1)).mean()))
    return float(np.mean(errs)) if errs else None


def target_demos(path: str | None) -> dict[str, list]:
    from lit_switch.data.store import load_split

    if not path or not (Path(path) / "manifest.json").is_file():
        return {}
    return {task: load_split(path, "targets", task=task) for task in TARGET_TASKS}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=None, help="dataset (default: data/default, else synthetic)")
    ap.add_argument("--steps", type=int, default=600, help="optimiser steps per copy")
    ap.add_argument("--block", type=int, default=50, help="steps per timed block (the copies alternate)")
    ap.add_argument("overrides", nargs="*", help="config overrides (default preset)")
    args = ap.parse_args()
    warnings.filterwarnings("ignore")
    torch.set_num_threads(1)
    cfg = load_config(["preset=default", *args.overrides])
    trajs, source = load_data(args.data)
    dm = datamodule_for("distance", cfg, trajs)
    copies = {"default": bare_fit("distance", cfg, dm), "flushed": bare_fit("distance", cfg, dm)}
    stream = _batch_stream(dm)
    blocks = []
    cpu = {k: 0.0 for k in copies}
    for start in range(0, args.steps, args.block):
        batches = list(itertools.islice(stream, min(args.block, args.steps - start)))
        row = {"steps": start + len(batches)}
        names = list(copies) if (start // args.block) % 2 == 0 else list(copies)[::-1]  # neither always first
        for name in names:
            model, step = copies[name]
            torch.set_flush_denormal(name == "flushed")
            t0 = time.process_time()
            for b in batches:
                step(b)
            dt = time.process_time() - t0
            torch.set_flush_denormal(False)
            cpu[name] += dt
            row[f"{name}_ms"] = round(1e3 * dt / len(batches), 2)
        row["denormals"] = denormal_sources(copies["default"][0], batches[-1])
        blocks.append(row)
        where = ", ".join(f"{k} {100 * v:.3f}%" for k, v in row["denormals"].items())
        print(f"steps {row['steps']:>5}: {row['default_ms']:7.2f} ms/step default, {row['flushed_ms']:7.2f} flushed; "
              f"denormal entries (default): {where}", flush=True)
    view = str(copies["default"][0].hparams.state_view)
    demos = target_demos(args.data)
    states = torch.as_tensor(dm.val.states if getattr(dm, "val", None) is not None else dm.train.states)[:4096]
    with torch.no_grad():
        emb = {k: m.embed(states) for k, (m, _) in copies.items()}
    result = {k: {"val_loss": round(val_loss(m, dm), 6), "lookup_err": lookup_error(m, demos, view)}
              for k, (m, _) in copies.items()}
    emb_diff = float((emb["default"] - emb["flushed"]).abs().max())
    sps = {k: args.steps / cpu[k] for k in copies}
    for k, r in result.items():
        print(f"{k:<8} {sps[k]:6.1f} steps/s   val loss {r['val_loss']:.6f}   look-up error {r['lookup_err']}")
    print(f"largest embedding difference: {emb_diff}")
    out = {"name": "denormals", "unit": "optimiser steps/s (CPU time)", "component": "distance",
           "value": round(sps["flushed"], 2), "baseline": round(sps["default"], 2),
           "ratio": round(sps["flushed"] / sps["default"], 3), "target": TARGET,
           "val_loss": {k: r["val_loss"] for k, r in result.items()},
           "lookup_err": {k: r["lookup_err"] for k, r in result.items()}, "max_embedding_diff": emb_diff,
           "blocks": blocks, "steps": args.steps, "batch_size": dm.batch_size, "data": source}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
