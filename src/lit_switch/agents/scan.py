"""Offline demonstration scanning with the skill VAE (paper Sec. 2.4.2, Algorithm 3).

For every window t = 0..T-H of the demo, l_t = (1/H) sum_k ||a_{t+k} - pi(s_{t+k}, z)||^2 with
z from q_phi(z | tau) (the mean by default: ``skill_vae.recon_z``); the window's terminal state
t + H - 1 is labelled "skill" when l_t < alpha. At acting time the label at i* + H - 1, the end
of the window that starts at the nearest demo state i*, decides the policy (``agents.switch``).
``calibrate_alpha`` is the automatic threshold: a multiple of the VAE's mean per-window error on
its own training windows (Sec. 2.4.2: alpha "can be set
according to the average reconstruction loss during the training of the skill VAE"; our errors
are not on the paper's scale, so the paper's fixed values label nothing).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor


def windows(states: Tensor, actions: Tensor, horizon: int) -> tuple[Tensor, Tensor, np.ndarray]:
    """(T+1, d), (T, a) -> states (W, H, d), actions (W, H, a), starts (W,) for t = 0..T-H."""
    T = len(actions)
    starts = np.arange(0, T - horizon + 1)
    if len(starts) == 0:
        return states[:0, None].expand(0, horizon, -1), actions[:0, None].expand(0, horizon, -1), starts
    ix = torch.as_tensor(starts[:, None] + np.arange(horizon)[None])
    return states[ix], actions[ix], starts


@torch.no_grad()
def scan_demo(vae, demo_states: Tensor, demo_actions: Tensor, alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """Algorithm 3: (labels (T+1,) bool, errors (T+1,) float, NaN where no window ends there)."""
    H = int(vae.hparams.horizon)
    n = len(demo_states)
    labels = np.zeros(n, dtype=bool)
    errors = np.full(n, np.nan)
    s, a, starts = windows(demo_states, demo_actions, H)
    if len(starts):
        err = vae.reconstruction_error(s, a).double().numpy()
        ends = starts + H - 1
        errors[ends] = err
        labels[ends] = err < alpha
    return labels, errors


@torch.no_grad()
def calibrate_alpha(vae, states: Tensor, actions: Tensor, scale: float) -> float:
    """``scale`` x the VAE's mean error over windows states (W, H, d), actions (W, H, a)."""
    if not scale > 0:
        raise ValueError(f"switch.auto_scale={scale} must be > 0")
    if len(states) == 0:
        raise ValueError("no windows to calibrate alpha on")
    return float(scale * vae.reconstruction_error(states, actions).double().mean())


@torch.no_grad()
def relative_scan(vae, gcbc, demo_states: Tensor, demo_actions: Tensor) -> tuple[np.ndarray, np.ndarray]:
    """The relative scan (not the paper's; ``switch_rel``): (labels (T+1,) bool, scores (T+1,) float, NaN
    where no window ends there).

    At every demo state s_i each policy acts as the agent would there, towards the subgoal s_{i+H}:
    the skill decoder with q_psi's mean z, and GCBC. Their squared action errors against the demo's
    a_i are averaged over each window t..t+H-1; the window's end t + H - 1 is labelled "skill" where
    the skills' mean error is below GCBC's. The score is the difference (skills minus GCBC). No
    threshold: each run's own fine-tuned policies are compared on its own demo.
    """
    H = int(vae.hparams.horizon)
    n, T = len(demo_states), len(demo_actions)
    labels = np.zeros(n, dtype=bool)
    scores = np.full(n, np.nan)
    if T < H:
        return labels, scores
    states = demo_states[:T]
    goals = demo_states[torch.clamp(torch.arange(T) + H, max=n - 1)]
    skill = vae.decode(states, vae.infer_z(states, goals, sample=False))
    actions = demo_actions.to(skill.dtype)
    gap = (((skill - actions) ** 2).sum(-1) - ((gcbc.act(states, goals) - actions) ** 2).sum(-1)).double().numpy()
    window = np.convolve(gap, np.full(H, 1.0 / H), mode="valid")  # (T - H + 1,): the mean over t..t+H-1
    ends = np.arange(len(window)) + H - 1
    scores[ends] = window
    labels[ends] = window < 0
    return labels, scores
