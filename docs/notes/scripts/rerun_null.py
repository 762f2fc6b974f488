"""What share of cells the rerun-stability criterion gives when the two bases are exchangeable.

The criterion (paper/compare.py): a cell agrees when each base's mean lies inside the other's 95%
interval. Even two draws from one distribution miss it now and then. This script pools the runs of
both results.json per cell of Tables 2 and 4 and deals them again into two bases, then scores the
criterion with the cells' own interval (``paper.aggregate.cell_levels``: two levels, each run keeping
its pretraining; ``--one-level``: the runs alone, ``cell_interval``):

- ``runs``: the pooled runs dealt at random into two halves (runs exchangeable);
- ``pretrainings``: the four pretrainings dealt into two pairs, each run staying with its own
  (runs of one pretraining move together; the three pairings, one of which is the real split).

    .venv/bin/python docs/notes/scripts/rerun_null.py docs/results.json docs/rerun-seed1/results.json

Prints the observed share and each null's mean share with its 5-95% range over the deals; then the
same for another criterion, which asks the question a rerun asks: does the 95% bootstrap interval
of the difference between the two bases' means (runs resampled within each base) hold 0?
"""

from __future__ import annotations

import argparse
import itertools
import json
from pathlib import Path

import numpy as np

from lit_switch.paper.aggregate import cell_interval, cell_levels
from lit_switch.paper.compare import DEFAULT_TABLES, cells, difference_holds_zero, means_inside

LEVELS = [2]


def _agree(a: list[dict], b: list[dict], reps: int) -> bool:
    """``means_inside`` on the two cells that ``a`` and ``b``'s runs make (``cell_levels`` or ``cell_interval``)."""
    def cell(runs):
        xs, ns = [r["success"] for r in runs], [r["episodes"] for r in runs]
        if LEVELS[0] == 1:
            mean, ci = cell_interval(xs, ns, reps, 0)
            return {"mean": mean, "ci95": ci}
        got = cell_levels(xs, ns, [(r["base"], r["pretrain_seed"]) for r in runs], reps, 0)
        return {"mean": got["mean"], "ci95": got["ci95"]}

    return means_inside(cell(a), cell(b))


def _diff_agree(a: list[dict], b: list[dict], reps: int) -> bool:
    return difference_holds_zero([r["success"] for r in a], [r["success"] for r in b], reps)


def _pretraining(base: int, run: dict) -> tuple:
    return (base, run["pretrain_seed"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    ap.add_argument("--deals", type=int, default=60)
    ap.add_argument("--reps", type=int, default=2000, help="bootstrap resamples per interval (the cells' own: 2000)")
    ap.add_argument("--one-level", action="store_true", help="the cells' runs-only interval instead of the two-level one")
    args = ap.parse_args()
    LEVELS[0] = 1 if args.one_level else 2
    ca, cb = (cells(json.loads(p.read_text()), DEFAULT_TABLES) for p in (args.a, args.b))
    for base, cs in enumerate((ca, cb)):  # each run keeps its base: its pretraining's key
        for c in cs.values():
            c["runs"] = [{**r, "base": base} for r in c["runs"]]
    common = sorted(set(ca) & set(cb))
    observed = np.mean([_agree(ca[k]["runs"], cb[k]["runs"], args.reps) for k in common])
    observed_diff = np.mean([_diff_agree(ca[k]["runs"], cb[k]["runs"], args.reps) for k in common])
    rng = np.random.default_rng(0)
    by_runs, by_runs_diff = [], []
    for _ in range(args.deals):
        got, got_diff = [], []
        for k in common:
            pool = ca[k]["runs"] + cb[k]["runs"]
            idx = rng.permutation(len(pool))
            half = len(ca[k]["runs"])
            a, b = [pool[i] for i in idx[:half]], [pool[i] for i in idx[half:]]
            got.append(_agree(a, b, args.reps))
            got_diff.append(_diff_agree(a, b, args.reps))
        by_runs.append(np.mean(got))
        by_runs_diff.append(np.mean(got_diff))
    by_pre = []
    for k in common:
        runs = [(_pretraining(0, r), r) for r in ca[k]["runs"]] + [(_pretraining(1, r), r) for r in cb[k]["runs"]]
        pres = sorted({p for p, _ in runs}, key=str)
        by_pre.append([])
        for pair in itertools.combinations(pres[1:], len(pres) // 2 - 1):  # pairings: the first pretraining's partners
            left = {pres[0], *pair}
            a = [r for p, r in runs if p in left]
            b = [r for p, r in runs if p not in left]
            by_pre[-1].append(_agree(a, b, args.reps))
    pairings = np.mean(np.array(by_pre), axis=0)
    print(f"cells: {len(common)}; observed share {observed:.3f}")
    print(f"runs dealt at random ({args.deals} deals): mean {np.mean(by_runs):.3f}, "
          f"5-95% [{np.quantile(by_runs, 0.05):.3f}, {np.quantile(by_runs, 0.95):.3f}]")
    print("pretrainings dealt in pairs (the first is the real split): " + ", ".join(f"{s:.3f}" for s in pairings))
    print(f"difference criterion: observed {observed_diff:.3f}; runs dealt at random: mean {np.mean(by_runs_diff):.3f}, "
          f"5-95% [{np.quantile(by_runs_diff, 0.05):.3f}, {np.quantile(by_runs_diff, 0.95):.3f}]")
    print(json.dumps({"name": "rerun_null", "levels": LEVELS[0], "observed": float(observed), "observed_difference": float(observed_diff),
                      "difference_runs_mean": float(np.mean(by_runs_diff)), "runs_mean": float(np.mean(by_runs)),
                      "runs_q05": float(np.quantile(by_runs, 0.05)), "runs_q95": float(np.quantile(by_runs, 0.95)),
                      "pretraining_pairings": [float(s) for s in pairings]}))


if __name__ == "__main__":
    main()
