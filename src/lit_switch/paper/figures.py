"""The PNG figures of ``lit-switch paper`` (matplotlib, Agg backend: no display needed).

- ``switching_figure``: per task, the switching score of the first evaluation episode of each
  Switch variant over time (classifier output f(s, g) for CLS; the scan's reconstruction error
  at the retrieved demo window for VAE and OldVAE), the steps the skills acted marked, the
  threshold drawn, and each completed subtask's zone shaded (Figures 4 and 5);
- ``success_bars``: success rate with its 95% interval per agent and task;
- ``start_curves``: success against the start distance;
- ``profile_figure``: rliable's performance profiles (score distributions over runs and tasks).

A cell is a ``results.json`` cell: ``mean`` over runs and its ``ci95``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from lit_switch.paper.reference import LABELS  # noqa: E402
from lit_switch.paper.zones import zone_spans  # noqa: E402

VARIANTS = ("switch_cls", "switch_vae", "switch_oldvae")


def switching_figure(task: str, episodes: dict, thresholds: dict, path: Path) -> Path | None:
    """Figure 4/5 for ``task`` from ``episodes`` (agent -> episode dicts); None if no variant ran."""
    rows = [v for v in VARIANTS if episodes.get(v)]
    if not rows:
        return None
    fig, axes = plt.subplots(len(rows), 1, figsize=(8, 2.2 * len(rows)), sharex=True, squeeze=False)
    for ax, v in zip(axes[:, 0], rows, strict=True):
        e = episodes[v][0]
        score = [float("nan") if s is None else s for s in e["trace"]["score"]]
        steps = range(len(score))
        for sub, a, b in zone_spans(e):
            ax.axvspan(a, b, color="tab:green", alpha=0.2, lw=0)
            ax.text((a + b) / 2, 1.0, sub, transform=ax.get_xaxis_transform(), ha="center", va="bottom", fontsize=7)
        ax.plot(steps, score, color="black", lw=1)
        skill = [i for i, p in enumerate(e["trace"]["policy"]) if p == "skill"]
        ax.scatter(skill, [score[i] for i in skill], s=4, color="tab:blue", label="skills acted", zorder=3)
        if v in thresholds:
            ax.axhline(thresholds[v], color="tab:red", lw=0.8, ls="--", label="threshold")
        ax.set_ylabel("f(s, g)" if v == "switch_cls" else "recon. error", fontsize=8)
        ax.set_title(f"{LABELS[v]}: seed {e['seed']}, {e['reward']}/4 subtasks", fontsize=9)
        if v != "switch_cls":
            ax.set_yscale("log")
    axes[0, 0].legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("env step")
    fig.suptitle(f"{task}: switching score over an episode (green: completed subtasks' zones)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def success_bars(cells: dict, tasks: list[str], agents: list[str], path: Path) -> Path:
    """Grouped bars: success rate per agent for each task, with the 95% interval as error bars."""
    fig, ax = plt.subplots(figsize=(max(6, 1.6 * len(tasks)), 3.2))
    width = 0.8 / max(1, len(agents))
    for j, a in enumerate(agents):
        xs, ys, lo, hi = [], [], [], []
        for i, t in enumerate(tasks):
            c = cells.get((t, a))
            if c is None:
                continue
            xs.append(i + (j - (len(agents) - 1) / 2) * width)
            ys.append(100 * c["mean"])
            lo.append(max(0.0, 100 * (c["mean"] - c["ci95"][0])))
            hi.append(max(0.0, 100 * (c["ci95"][1] - c["mean"])))
        ax.bar(xs, ys, width, yerr=[lo, hi], capsize=2, label=LABELS.get(a, a))
    ax.set_xticks(range(len(tasks)), tasks)
    ax.set_ylabel("success (%)")
    ax.set_ylim(0, 105)
    ax.legend(fontsize=7, ncol=4, loc="upper left")
    ax.set_title("Success rate, mean over runs with its 95% interval (one-shot, fine-tuned)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def start_curves(curves: dict, tasks: list[str], agents: list[str], path: Path, chosen: float | None = None) -> Path:
    """Success against the start distance sigma, one panel per task, one line per agent.

    ``curves[(task, agent)]`` = [(sigma, cell), ...] (results.json cells);
    the episodes start at the demo's own first state + N(0, sigma^2) on the arm joints. ``chosen``
    (the sigma of the demo-centred tables) is marked.
    """
    fig, axes = plt.subplots(1, len(tasks), figsize=(2.7 * len(tasks) + 1.2, 2.8), sharey=True, squeeze=False)
    for ax, t in zip(axes[0], tasks, strict=True):
        for a in agents:
            pts = sorted(curves.get((t, a), []), key=lambda p: p[0])
            if not pts:
                continue
            style = {"ls": "--", "color": "black"} if a == "replay" else {}
            ax.errorbar([p[0] for p in pts], [100 * p[1]["mean"] for p in pts],
                        yerr=[[max(0.0, 100 * (p[1]["mean"] - p[1]["ci95"][0])) for p in pts],
                              [max(0.0, 100 * (p[1]["ci95"][1] - p[1]["mean"])) for p in pts]],
                        marker=".", capsize=2, lw=1, label=LABELS.get(a, a), **style)
        if chosen is not None:
            ax.axvline(chosen, color="grey", lw=0.8, ls=":")
        ax.set_title(t, fontsize=9)
        ax.set_xlabel("sigma around the demo's start (rad)", fontsize=7)
        ax.tick_params(labelsize=7)
    axes[0, 0].set_ylabel("success (%)")
    axes[0, 0].set_ylim(-3, 103)
    axes[0, -1].legend(fontsize=6, loc="upper right")
    fig.suptitle("Success against the start distance (episodes start at the demo's first state + N(0, sigma^2) on the arm)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def profile_figure(profile: dict, path: Path, title: str) -> Path:
    """rliable's performance profiles: per agent, the share of runs (over every task) whose success
    exceeds tau, with its 95% band; ``profile = {"taus": [...], agent: {"profile", "lo", "hi"}}``."""
    taus = profile["taus"]
    fig, ax = plt.subplots(figsize=(5.5, 3.4))
    for a, v in profile.items():
        if a == "taus":
            continue
        style = {"ls": "--", "color": "black"} if a == "replay" else {}
        line, = ax.plot(taus, v["profile"], lw=1.2, label=LABELS.get(a, a), **style)
        ax.fill_between(taus, v["lo"], v["hi"], color=line.get_color(), alpha=0.15, lw=0)
    ax.set_xlabel("success rate of a run (tau)")
    ax.set_ylabel("share of runs with success > tau")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(fontsize=6, ncol=2, loc="upper right")
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
