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
Prints a table and, as the last line, one JSON object.

    .venv/bin/python scripts/check_pretrained.py [--alias pretrained] [--data data/default]
"""

from __future__ import annotations

import argparse
import json
import os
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
from lit_switch.pipelines.generate import output_dir  # noqa: E402
from lit_switch.registry.load import load_component  # noqa: E402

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
    ap.add_argument("--alias", default="pretrained")
    ap.add_argument("--data", default=str(output_dir(load_config([]))), help="dataset folder (default: the default preset's)")
    args = ap.parse_args()
    models = {c: load_component(c, alias=args.alias) for c in ("skill_vae", "distance", "gcbc", "bc", "classifier")}
    view = models["gcbc"].hparams.get("state_view", "positions")
    train = load_split(args.data, "subtask_local")
    mean_action = torch.as_tensor(np.concatenate([tr.actions for tr in train]).mean(0))
    rows = {task: check_task(task, load_split(args.data, "targets", task=task), models, mean_action, view)
            for task in TARGET_TASKS}
    keys = list(next(iter(rows.values())))
    mean = {k: float(np.mean([r[k] for r in rows.values()])) for k in keys}
    print(f"{'':20}" + "".join(f"{t:>8}" for t in [*rows, "mean"]))
    for k in keys:
        print(f"{k:20}" + "".join(f"{r[k]:8.3f}" for r in [*rows.values(), mean]))
    print(json.dumps({"name": "check_pretrained", "alias": args.alias, "tasks": rows, "mean": mean}))


if __name__ == "__main__":
    main()
