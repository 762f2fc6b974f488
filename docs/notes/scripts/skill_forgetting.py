"""What a skill fine-tuning keeps and what it loses, offline: the action error of registered
skill-VAE versions on the target demo's windows and on windows of the offline data.

For each window (s_t..s_{t+H}, a_t..a_{t+H-1}) two errors, in the units of Algorithm 3 (squared
action error summed over dimensions, mean over the H steps):
- ``act``: z = q_psi's mean for (s_t, s_{t+goal_offset}), then the decoder on s_t..s_{t+H-1}
  (how the skill agents act when the subgoal is right);
- ``recon``: z = q_phi's mean of the window itself (the scan's error).
The windows are a seeded sample of the task's first demo (the fine-tuning demo) and of the
offline data, the same for every version. This is an offline measure: it says where a fine-tuning moved the skills, not what they do closed
loop (docs/notes/scripts/skill_finetune_sweep.py).

    .venv/bin/python docs/notes/scripts/skill_forgetting.py task=task2 \\
        --versions pretrained=models:/lit-switch-skill_vae/1,alone=models:/lit-switch-skill_vae/7

Prints one row per version and as its last line a JSON object.
"""

from __future__ import annotations

import argparse
import json
import os

os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from lit_switch.config import load_config  # noqa: E402
from lit_switch.data import samplers as S  # noqa: E402
from lit_switch.data.datamodule import FlatBuffer  # noqa: E402
from lit_switch.registry.load import load_component  # noqa: E402
from lit_switch.stages.inputs import read_inputs  # noqa: E402
from lit_switch.stages.resolve import inputs_of  # noqa: E402


def window_errors(vae, states: torch.Tensor, actions: torch.Tensor) -> dict[str, float]:
    """Mean ``act`` and ``recon`` errors of windows states (B, H+1, d), actions (B, H, a)."""
    H, g = actions.shape[1], int(vae.hparams.goal_offset)
    with torch.no_grad():
        z = vae.infer_z(states[:, 0], states[:, g], sample=False)
        a_hat = vae.decode(states[:, :H], z[:, None].expand(-1, H, -1))
        act = ((a_hat - actions) ** 2).sum(-1).mean(-1)
        recon = vae.reconstruction_error(states, actions, sample=False)
    return {"act": float(act.mean()), "recon": float(recon.mean())}


def windows(buf: FlatBuffer, horizon: int, n: int, seed: int) -> tuple[torch.Tensor, torch.Tensor]:
    """A seeded sample of n windows of ``buf`` (uniform over its windows, with replacement)."""
    s_rows, a_rows = S.skill_windows(buf.table, horizon, n, np.random.default_rng(seed))
    st, ac = buf.states.numpy(), buf.actions.numpy()
    return torch.from_numpy(st[s_rows]), torch.from_numpy(ac[a_rows])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--versions", required=True, help="comma list of label=models:/... URIs")
    ap.add_argument("--windows", type=int, default=4096, help="windows sampled (seeded) from the demo and from the offline data")
    args, overrides = ap.parse_known_args()
    cfg = load_config(overrides)
    got = read_inputs(inputs_of(cfg))
    offline, demos = got.offline, got.demos
    H = int(cfg.skill_vae.horizon)
    view = str(cfg.data.state_view)
    demo_w = windows(FlatBuffer.build(demos[:1], view), H, args.windows, int(cfg.seed))
    off_w = windows(FlatBuffer.build(offline, view), H, args.windows, int(cfg.seed))
    rows = []
    for item in args.versions.split(","):
        label, _, uri = item.partition("=")
        vae = load_component(uri, cfg=cfg)
        vae.eval()
        d, o = window_errors(vae, *demo_w), window_errors(vae, *off_w)
        rows.append({"label": label, "uri": uri, "demo": d, "offline": o})
        print(f"{label:12s} demo act {d['act']:.4f} recon {d['recon']:.4f}   offline act {o['act']:.4f} "
              f"recon {o['recon']:.4f}   {uri}", flush=True)
    print(json.dumps({"name": "skill_forgetting", "overrides": overrides, "windows": args.windows, "rows": rows}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
