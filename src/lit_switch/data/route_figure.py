"""The route figure: every demo's tool-point path per subtask and transit, coloured by its mode."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lit_switch.data.routes import cluster, features, route_paths
from lit_switch.data.trajectory import Trajectory

COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def draw_routes(play: list[Trajectory], out: str, transits: int = 8, min_demos: int = 4) -> Path:
    """Draw the subtasks' approach paths and the ``transits`` most taken transits to ``out`` (PNG),
    each route that at least ``min_demos`` demos take (the realism block counts those of 20 or more).

    One 3-D panel per route (world x, y, z in metres), one line per demo in its mode's colour;
    the title gives the mode shares (``data.routes.cluster``).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = {k: v for k, v in route_paths(play).items() if len(v) >= min_demos}
    subtasks = sorted(k for k in paths if "->" not in k)
    moves = sorted((k for k in paths if "->" in k), key=lambda k: -len(paths[k]))[:transits]
    keys = subtasks + moves
    cols = 5
    rows = max(1, -(-len(keys) // cols))
    fig = plt.figure(figsize=(4 * cols, 3.6 * rows))
    for i, key in enumerate(keys):
        ax = fig.add_subplot(rows, cols, i + 1, projection="3d")
        labels = cluster(np.stack([features(key, p) for p in paths[key]]))
        for p, lab in zip(paths[key], labels, strict=True):
            ax.plot(p[:, 0], p[:, 1], p[:, 2], color=COLOURS[lab % len(COLOURS)], lw=0.6, alpha=0.5)
        shares = np.bincount(labels) / len(labels)
        ax.set_title(f"{key}\n{len(labels)} demos, modes " + " / ".join(f"{100 * s:.0f}%" for s in shares),
                     fontsize=8)
        ax.tick_params(labelsize=6)
    fig.tight_layout()
    path = Path(out)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=60)
    plt.close(fig)
    return path
