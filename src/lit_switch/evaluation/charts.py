"""Pictures logged beside the numbers: a fit's training curves and an evaluation's success chart.

MLflow's UI draws metrics interactively; these PNG artifacts (``curves.png`` of every pretraining
and fine-tuning run, ``evaluation/success.png`` of every evaluation) are what a run's artifact
page, a pulled run folder or a report can show without the UI.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def log_curves(client, run_id: str) -> str | None:
    """Plot every ``train/*`` and ``val/*`` metric of ``run_id`` against the step; log ``curves.png``."""
    keys = sorted(k for k in client.get_run(run_id).data.metrics if k.startswith(("train/", "val/")))
    if not keys:
        return None
    fig, axes = plt.subplots(1, len(keys), figsize=(3.2 * len(keys), 2.6), squeeze=False)
    for ax, key in zip(axes[0], keys, strict=True):
        hist = sorted(client.get_metric_history(run_id, key), key=lambda m: m.step)
        ax.plot([m.step for m in hist], [m.value for m in hist], lw=1, marker="." if len(hist) < 30 else None)
        ax.set_title(key, fontsize=8)
        ax.set_xlabel("step", fontsize=7)
        ax.tick_params(labelsize=7)
    fig.tight_layout()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "curves.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        client.log_artifact(run_id, str(path))
    return "curves.png"


def log_success_chart(client, run_id: str, result: dict) -> str:
    """Bars of each agent's success rate with its 95% interval; logged as ``evaluation/success.png``."""
    agents = list(result["agents"])
    s = [100 * result["agents"][a]["success_rate"] for a in agents]
    # an interval that misses its point by rounding draws no bar below zero (matplotlib refuses one)
    lo = [max(0.0, 100 * (result["agents"][a]["success_rate"] - result["agents"][a]["success_ci95"][0])) for a in agents]
    hi = [max(0.0, 100 * (result["agents"][a]["success_ci95"][1] - result["agents"][a]["success_rate"])) for a in agents]
    r = [result["agents"][a]["mean_reward"] for a in agents]
    fig, ax = plt.subplots(figsize=(max(4, 0.9 * len(agents)), 3))
    ax.bar(agents, s, yerr=[lo, hi], capsize=3, color="tab:blue")
    for i, v in enumerate(r):
        ax.text(i, 2, f"{v:.2f}", ha="center", fontsize=7, color="white" if s[i] > 10 else "black")
    ax.set_ylim(0, 105)
    ax.set_ylabel("success (%)")
    ax.set_title(f"{result['task']}: {result['seeds']} episodes per agent (mean reward in the bars)", fontsize=9)
    ax.tick_params(axis="x", labelrotation=30, labelsize=7)
    fig.tight_layout()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "success.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        client.log_artifact(run_id, str(path), "evaluation")
    return "evaluation/success.png"
