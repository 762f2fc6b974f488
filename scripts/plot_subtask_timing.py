"""Subtask timing of a dataset's play demos: when in each demo each subtask's reward arrives.

    .venv/bin/python scripts/plot_subtask_timing.py data/default docs/img/subtask_timing.png

Left: the reward step of every demo per subtask (one dot per demo, jittered; bar = median).
Right: the reward step of the 1st, 2nd, 3rd and 4th subtask of each demo (histograms).
Works on anything ``load_split`` reads (a generated folder, a D4RL hdf5, a Minari dataset).
"""

from __future__ import annotations

import argparse
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from lit_switch.data.stats import reward_timing  # noqa: E402
from lit_switch.data.store import load_split  # noqa: E402
from lit_switch.errors import UserError  # noqa: E402
from lit_switch.kitchen.tasks import SUBTASKS  # noqa: E402


def plot(path: str, out: str) -> None:
    play = load_split(path, "play")
    timing = reward_timing(play)
    rng = np.random.default_rng(0)
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2), gridspec_kw={"width_ratios": [1.3, 1]})
    for j, s in enumerate(SUBTASKS):
        steps = np.asarray(timing[s])
        if steps.size:
            a.scatter(steps, j + rng.uniform(-0.25, 0.25, steps.size), s=6, alpha=0.4)
            a.plot([np.median(steps)] * 2, [j - 0.35, j + 0.35], color="k", lw=2)
    a.set_yticks(range(len(SUBTASKS)), [f"{s} (n={len(timing[s])})" for s in SUBTASKS])
    a.invert_yaxis()
    a.set_xlabel("reward step in the demo")
    a.set_title("reward step per subtask (bar: median)")
    by_pos: list[list[int]] = [[], [], [], []]
    for tr in play:
        steps = sorted(v for k, v in tr.reward_steps().items() if k in tr.tasks)
        for i, t in enumerate(steps[:4]):
            by_pos[i].append(t)
    bins = np.arange(0, max((max(p) for p in by_pos if p), default=1) + 10, 10)
    for i, p in enumerate(by_pos):
        if p:
            b.hist(p, bins=bins, alpha=0.6, label=f"subtask {i + 1} (median {int(np.median(p))})")
    b.axvline(280, color="k", ls="--", lw=1)
    b.text(282, b.get_ylim()[1] * 0.9, "280", fontsize=8)
    b.set_xlabel("reward step in the demo")
    b.set_ylabel("demos")
    b.set_title(f"{len(play)} play demos: reward step by position")
    b.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("path", help="generated folder, D4RL hdf5 or Minari dataset")
    p.add_argument("out", help="PNG to write")
    args = p.parse_args(argv)
    try:
        plot(args.path, args.out)
    except UserError as e:
        print(f"plot_subtask_timing: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
