"""Train the default skill VAE config for N steps over K seeds; report whether each stays finite.

Each seed is one fit through the project's own ``build_trainer`` (its optimiser, gradient
clipping and ``StopOnNonFinite`` guard; no logger, checkpoints in a temporary folder), on the
subtask_local split of a dataset folder. Per seed it prints the loss, the eq. 2 prior term and
the reconstruction term at the start and at the end (mean of the last 50 steps), the largest
loss, the gradient norm before clipping (largest, median, steps over 1 / 10 / 100 / 1000),
the largest step of q_psi's parameters, and where a fit diverged, the step. The last line is
one JSON object. The figures of docs/components.md ("Why the skill VAE diverged"):

    .venv/bin/lit-switch data generate preset=default out=/tmp/skvae_default   # smoke: 0 of 5 seeds diverge
    .venv/bin/python docs/notes/scripts/skill_vae_seeds.py --data /tmp/skvae_default --steps 1000 --seeds 5
    # FIST's optimiser, no clipping (what diverged: seeds 0 and 3 at step 3):
    .venv/bin/python docs/notes/scripts/skill_vae_seeds.py --data /tmp/skvae_default --steps 60 --seeds 5 \\
        skill_vae.optimizer=radam skill_vae.grad_clip=null

Extra ``key=value`` arguments override the config (default preset) as on the CLI.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import tempfile
import time
import warnings

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")
warnings.filterwarnings("ignore")

import lightning as L  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402
from lightning.pytorch.callbacks import Callback  # noqa: E402

from lit_switch.components import build_component, datamodule_for  # noqa: E402
from lit_switch.config import load_config  # noqa: E402
from lit_switch.data.store import load_split  # noqa: E402
from lit_switch.errors import UserError  # noqa: E402
from lit_switch.stages.trainer import build_trainer  # noqa: E402

TAIL = 50  # steps averaged for the "final" figures


class Record(Callback):
    """Per step: loss, prior term, gradient norm before clipping, norm of q_psi's parameter step."""

    def __init__(self) -> None:
        self.loss: list[float] = []
        self.prior: list[float] = []
        self.recon: list[float] = []
        self.grad: list[float] = []
        self.step: list[float] = []
        self._before: list[torch.Tensor] = []

    def on_train_batch_start(self, trainer, pl_module, batch, batch_idx) -> None:
        self._before = [p.detach().clone() for p in pl_module.prior.parameters()]

    def on_before_optimizer_step(self, trainer, pl_module, optimizer) -> None:  # before clipping
        grads = [p.grad for p in pl_module.parameters() if p.grad is not None]
        self.grad.append(float(torch.nn.utils.get_total_norm(grads)))

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx) -> None:
        self.loss.append(float(outputs["loss"]))
        self.prior.append(float(trainer.callback_metrics["train/prior"]))
        self.recon.append(float(trainer.callback_metrics["train/recon"]))
        d = sum(float(((p.detach() - q) ** 2).sum()) for p, q in zip(pl_module.prior.parameters(), self._before, strict=True))
        self.step.append(math.sqrt(d))


def fit_seed(seed: int, steps: int, trajs: list, overrides: list[str]) -> dict:
    cfg = load_config([f"seed={seed}", f"skill_vae.max_steps={steps}", "trainer.progress_bar=false",
                       "trainer.log_every_n_steps=1", *overrides])
    L.seed_everything(seed, workers=True, verbose=False)  # as stages.pretrain.train_one
    dm = datamodule_for("skill_vae", cfg, trajs)
    model = build_component("skill_vae", cfg, dm)
    rec = Record()
    error = None
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        trainer = build_trainer(cfg, "skill_vae", tmp, logger=False, callbacks=[rec])
        try:
            trainer.fit(model, datamodule=dm)
        except UserError as e:
            error = str(e)
    n = len(rec.loss)
    tail = slice(max(0, n - TAIL), n)
    return {
        "seed": seed, "steps": n, "finite": error is None, "diverged_at": trainer.global_step - 1 if error else None,
        "loss_first": rec.loss[0] if n else None, "prior_first": rec.prior[0] if n else None,
        "loss_final": float(np.mean(rec.loss[tail])) if n else None,
        "prior_final": float(np.mean(rec.prior[tail])) if n else None,
        "recon_first": rec.recon[0] if n else None, "recon_final": float(np.mean(rec.recon[tail])) if n else None,
        "loss_max": max(rec.loss, default=None), "grad_norm_max": max(rec.grad, default=None),
        "grad_norm_median": float(np.median(rec.grad)) if rec.grad else None,
        "steps_over": {str(c): int(np.sum(np.asarray(rec.grad) > c)) for c in (1, 10, 100, 1000)},
        "prior_step_max": max(rec.step, default=None), "loss_first5": rec.loss[:5],
        "prior_step_first5": rec.step[:5], "fit_s": round(time.perf_counter() - t0, 1), "error": error,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", required=True, help="dataset folder (lit-switch data generate ... out=DIR)")
    ap.add_argument("--steps", type=int, default=1000, help="optimiser steps per seed")
    ap.add_argument("--seeds", type=int, default=5, help="seeds 0 .. K-1")
    ap.add_argument("overrides", nargs="*", help="config key=value overrides (e.g. skill_vae.optimizer=radam)")
    args = ap.parse_args()
    torch.set_num_threads(1)
    logging.getLogger("lightning.pytorch").setLevel(logging.WARNING)  # no per-fit banner
    trajs = load_split(args.data, "subtask_local")
    rows = []
    for seed in range(args.seeds):
        r = fit_seed(seed, args.steps, trajs, args.overrides)
        rows.append(r)
        fmt = lambda x: "-" if x is None else f"{x:.3g}"  # noqa: E731
        print(f"seed {seed}: {'finite' if r['finite'] else 'DIVERGED at step ' + str(r['diverged_at'])}; "
              f"loss {fmt(r['loss_first'])} -> {fmt(r['loss_final'])} (max {fmt(r['loss_max'])}); "
              f"prior {fmt(r['prior_first'])} -> {fmt(r['prior_final'])}; "
              f"recon {fmt(r['recon_first'])} -> {fmt(r['recon_final'])}; |grad| max {fmt(r['grad_norm_max'])} "
              f"median {fmt(r['grad_norm_median'])}, steps over 1/10/100/1000 {'/'.join(map(str, r['steps_over'].values()))}; "
              f"max |step q_psi| {fmt(r['prior_step_max'])}; {r['fit_s']} s", flush=True)
    print(json.dumps({"name": "skill_vae_seeds", "data": args.data, "steps": args.steps,
                      "overrides": args.overrides, "all_finite": all(r["finite"] for r in rows), "seeds": rows}))


if __name__ == "__main__":
    main()
