"""Offline check that registered (pretrained) components carry the signals the agents need.

On the held-out target demos (never seen in training), for each of the five target tasks:
- skill VAE, Algorithm 3: the per-window action reconstruction error, assigned to the window's
  last step, inside the subtask windows of Table 6 (the "green zone" of Fig. 4) vs outside;
- classifier: f(s_t, g = s_{t+H}) inside vs outside;
- GCBC / BC: action squared error on the demo (g = s_{t+H}), inside vs outside, against
  predicting the training data's mean action;
- distance: subgoal look-up across two demos of the same task: for every state of demo 1 the
  nearest state of demo 0 by d, and the error in task progress |t0/T0 - t1/T1|, against the
  same look-up by Euclidean distance on normalised raw states.
Before that, every method an agent calls is run on the real states of each task's first demo:
SkillVAE.infer_z (sample and mean), decode, encode, reconstruction_error; Distance.embed and
distance; GCBC.act; BC.act; Classifier.score. Each output must have the documented shape and
be finite; otherwise the script prints what failed and exits 1 (e.g. a diverged skill VAE
whose q_psi is NaN). Prints a table and, as the last line, one JSON object.

    .venv/bin/python scripts/check_pretrained.py [--preset default] [--alias ALIAS] [--data DIR]

``--alias`` defaults to the preset's pretrained alias (``pretrained``, ``pretrained-smoke``, ...:
``registry/aliases.py``), ``--data`` to the preset's dataset folder.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")
os.environ.setdefault("MLFLOW_ENABLE_ARTIFACTS_PROGRESS_BAR", "false")
warnings.filterwarnings("ignore")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from lit_switch.config import load_config  # noqa: E402
from lit_switch.data.crop import crop_bounds  # noqa: E402
from lit_switch.data.store import load_split  # noqa: E402
from lit_switch.data.trajectory import state_view  # noqa: E402
from lit_switch.kitchen.tasks import TARGET_TASKS  # noqa: E402
from lit_switch.registry.aliases import pretrained_alias  # noqa: E402
from lit_switch.registry.load import load_component  # noqa: E402
from lit_switch.stages.resolve import output_dir  # noqa: E402

H = 10


def in_window_mask(traj) -> np.ndarray:
    """(T,) True where step t lies in some subtask's Table 6 crop window."""
    mask = np.zeros(len(traj), dtype=bool)
    for name, t_r in traj.reward_steps().items():
        a, b = crop_bounds(t_r, name, len(traj))
        mask[a:b] = True
    return mask


def split_means(values: np.ndarray, steps: np.ndarray, mask: np.ndarray) -> tuple[float, float]:
    return float(values[mask[steps]].mean()), float(values[~mask[steps]].mean())


def _check(name: str, out: torch.Tensor, shape: tuple[int, ...]) -> str | None:
    """None if ``out`` has ``shape`` and only finite entries, else what is wrong."""
    if tuple(out.shape) != shape:
        return f"{name}: shape {tuple(out.shape)}, expected {shape}"
    bad = int((~torch.isfinite(out)).sum())
    if bad:
        return f"{name}: {bad} of {out.numel()} outputs non-finite"
    return None


@torch.no_grad()
def check_api(task: str, demo, models, view: str) -> list[str]:
    """Run every agent-facing method on the demo's real states; return the failures (empty if none)."""
    s = torch.as_tensor(state_view(demo.observations, view, has_velocities=demo.has_velocities))
    a = torch.as_tensor(demo.actions)
    vae, dist = models["skill_vae"], models["distance"]
    h, z_dim = int(vae.hparams.horizon), int(vae.hparams.z_dim)
    d, n_act = s.shape[1], a.shape[1]
    B = len(demo) - h  # windows of H actions and H + 1 states, as in training
    win_s = torch.stack([s[t : t + h + 1] for t in range(B)])
    win_a = torch.stack([a[t : t + h] for t in range(B)])
    state, goal = s[:B], s[h : h + B]  # goal = s_{t+H}
    torch.manual_seed(0)
    z_mean = vae.infer_z(state, goal, sample=False)
    mu, log_std = vae.encode(win_s, win_a)
    outputs = {
        "skill_vae.infer_z(sample=True)": (vae.infer_z(state, goal, sample=True), (B, z_dim)),
        "skill_vae.infer_z(sample=False)": (z_mean, (B, z_dim)),
        "skill_vae.decode": (vae.decode(state, z_mean), (B, n_act)),
        "skill_vae.encode.mean": (mu, (B, z_dim)),
        "skill_vae.encode.log_std": (log_std, (B, z_dim)),
        "skill_vae.reconstruction_error": (vae.reconstruction_error(win_s, win_a), (B,)),
        "distance.embed": (dist.embed(state), (B, int(dist.hparams.embed_dim))),
        "distance.distance": (dist.distance(state, goal), (B,)),
        "gcbc.act": (models["gcbc"].act(state, goal), (B, n_act)),
        "bc.act": (models["bc"].act(state), (B, n_act)),
        "classifier.score": (models["classifier"].score(state, goal), (B,)),
    }
    fails = [f"{task}: {msg}" for name, (out, shape) in outputs.items() if (msg := _check(name, out, shape))]
    if not fails and d != int(vae.hparams.state_dim):
        fails.append(f"{task}: demo states are {d}-d, the skill VAE expects {vae.hparams.state_dim}")
    return fails


@torch.no_grad()
def check_task(task: str, demos, models, mean_action: torch.Tensor, view: str) -> dict:
    demo = demos[0]
    s = torch.as_tensor(state_view(demo.observations, view, has_velocities=demo.has_velocities))
    a = torch.as_tensor(demo.actions)
    T = len(demo)
    mask = in_window_mask(demo)
    starts = np.arange(0, T - H + 1)
    win_s = torch.stack([s[t : t + H] for t in starts])
    win_a = torch.stack([a[t : t + H] for t in starts])
    recon = models["skill_vae"].reconstruction_error(win_s, win_a).numpy()
    ends = starts + H - 1  # Algorithm 3 labels the window's terminal state
    t = np.arange(0, T - H)
    goal = s[t + H]
    score = models["classifier"].score(s[t], goal).numpy()
    gcbc = ((models["gcbc"].act(s[t], goal) - a[t]) ** 2).sum(-1).numpy()
    bc = ((models["bc"].act(s[t]) - a[t]) ** 2).sum(-1).numpy()
    base = ((mean_action - a[t]) ** 2).sum(-1).numpy()
    out = {
        "recon_in": split_means(recon, ends, mask)[0], "recon_out": split_means(recon, ends, mask)[1],
        "cls_in": split_means(score, t, mask)[0], "cls_out": split_means(score, t, mask)[1],
        "gcbc_mse_in": split_means(gcbc, t, mask)[0], "gcbc_mse_out": split_means(gcbc, t, mask)[1],
        "bc_mse_in": split_means(bc, t, mask)[0], "bc_mse_out": split_means(bc, t, mask)[1],
        "mean_action_mse": float(base.mean()),
    }
    if len(demos) > 1:
        d1 = demos[1]
        s1 = torch.as_tensor(state_view(d1.observations, view, has_velocities=d1.has_velocities))[:-1]
        s0 = s[:-1]
        e0, e1 = models["distance"].embed(s0), models["distance"].embed(s1)
        learned = torch.cdist(e1, e0).argmin(1).numpy()
        n = models["distance"].normalize
        raw = torch.cdist(n(s1), n(s0)).argmin(1).numpy()
        prog1 = np.arange(len(s1)) / len(s1)
        out["lookup_err_learned"] = float(np.abs(learned / len(s0) - prog1).mean())
        out["lookup_err_raw"] = float(np.abs(raw / len(s0) - prog1).mean())
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="default", help="the preset whose models and data are checked")
    ap.add_argument("--alias", default=None, help="registry alias (default: the preset's pretrained alias)")
    ap.add_argument("--data", default=None, help="dataset folder (default: the preset's)")
    args = ap.parse_args()
    cfg = load_config([f"preset={args.preset}"])
    args.alias = args.alias or pretrained_alias(cfg)
    args.data = args.data or str(output_dir(cfg))
    models = {c: load_component(c, alias=args.alias, cfg=cfg) for c in ("skill_vae", "distance", "gcbc", "bc", "classifier")}
    view = models["gcbc"].hparams.get("state_view", "positions")
    targets = {task: load_split(args.data, "targets", task=task) for task in TARGET_TASKS}
    fails = [f for task, demos in targets.items() for f in check_api(task, demos[0], models, view)]
    if fails:
        print(f"check_pretrained: {len(fails)} agent-facing output(s) wrong on real demo states "
              f"(alias {args.alias}):", file=sys.stderr)
        for f in fails:
            print(f"  {f}", file=sys.stderr)
        sys.exit(1)
    print(f"agent API: all outputs finite with the right shapes on {len(targets)} target demos")
    train = load_split(args.data, "subtask_local")
    mean_action = torch.as_tensor(np.concatenate([tr.actions for tr in train]).mean(0))
    rows = {task: check_task(task, demos, models, mean_action, view) for task, demos in targets.items()}
    keys = list(next(iter(rows.values())))
    mean = {k: float(np.mean([r[k] for r in rows.values()])) for k in keys}
    print(f"{'':20}" + "".join(f"{t:>8}" for t in [*rows, "mean"]))
    for k in keys:
        print(f"{k:20}" + "".join(f"{r[k]:8.3f}" for r in [*rows.values(), mean]))
    print(json.dumps({"name": "check_pretrained", "alias": args.alias, "tasks": rows, "mean": mean}))


if __name__ == "__main__":
    main()
