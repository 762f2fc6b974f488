"""Two-level intervals: resample the pretrainings, then the runs within each drawn pretraining.

A cell's R runs sit on P pretrainings (run r on pretraining r mod P), and runs that share a
pretraining are alike: a bootstrap that resamples the R runs as independent draws leaves the spread
between pretrainings out of the interval. The two-level (hierarchical) bootstrap draws P
pretrainings with replacement, then, within each drawn one, as many of its runs as it holds, with
replacement (Davison & Hinkley, *Bootstrap Methods and their Application*, 1997, Sec. 3.8; the
scheme Saravanan et al., *Application of the hierarchical bootstrap to multi-level data in
neuroscience*, 2020, test). Over several tasks the drawn pretrainings are shared (one pretraining
serves every task) and the runs are drawn per task, as rliable's stratified bootstrap draws them.

A resample is a count per run (how many times it was drawn), so every statistic here is a
weighted one and a whole bootstrap is a few array operations: ``counts`` draws them, the
``weighted_*`` functions evaluate a statistic on every resample at once. Pure numpy; a
``numpy.random.Generator`` seeded by the caller makes it repeatable.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence

import numpy as np


def group_ids(keys: Sequence[Hashable], universe: Sequence[Hashable]) -> np.ndarray:
    """The index in ``universe`` of each run's pretraining key."""
    where = {k: i for i, k in enumerate(universe)}
    return np.asarray([where[k] for k in keys], dtype=int)


def counts(groups: Sequence[np.ndarray], n_groups: int, reps: int, rng: np.random.Generator,
           levels: int = 2) -> list[np.ndarray]:
    """Per task, the ``(reps, runs)`` draw counts of a two-level resample (``levels=1``: the runs
    alone, stratified by task, as rliable's bootstrap draws them).

    ``groups[t]``: the pretraining index (0..``n_groups``-1) of each run of task t. Level one draws
    ``n_groups`` pretrainings with replacement, shared by every task; level two draws, per task and
    per drawn copy of pretraining g, as many of g's runs in that task as there are, with
    replacement: c copies of a pretraining with m runs is one multinomial draw of c * m runs."""
    out = []
    if levels == 1:
        for g in groups:
            n = len(g)
            out.append(rng.multinomial(n, np.full(n, 1.0 / n), size=int(reps)) if n else np.zeros((int(reps), 0)))
        return out
    drawn = rng.multinomial(int(n_groups), np.full(int(n_groups), 1.0 / n_groups), size=int(reps))  # (reps, G)
    for g in groups:
        g = np.asarray(g, dtype=int)
        w = np.zeros((int(reps), len(g)), dtype=np.int64)
        for k in np.unique(g):
            idx = np.flatnonzero(g == k)
            w[:, idx] = rng.multinomial(drawn[:, k] * len(idx), np.full(len(idx), 1.0 / len(idx)))
        out.append(w)
    return out


def weighted_mean(x: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``(reps,)`` means of ``x`` (runs,) under the counts ``w`` (reps, runs); NaN where a resample is empty."""
    total = w.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return (w @ np.asarray(x, dtype=float)) / np.where(total > 0, total, np.nan)


def weighted_iqm(x: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``(reps,)`` interquartile means: on each resample (x[i] repeated w[i] times), the mean of the
    sorted values from position int(n / 4) to n - int(n / 4), exactly as rliable's
    ``aggregate_iqm`` (``scipy.stats.trim_mean(x, 0.25)``) computes it on the expanded sample."""
    order = np.argsort(np.asarray(x, dtype=float), kind="stable")
    v, c = np.asarray(x, dtype=float)[order], np.asarray(w)[:, order].astype(float)
    n = c.sum(axis=1)
    lo = np.floor(0.25 * n)
    hi = n - lo
    end = np.cumsum(c, axis=1)
    start = end - c
    keep = np.clip(np.minimum(end, hi[:, None]) - np.maximum(start, lo[:, None]), 0.0, None)
    with np.errstate(invalid="ignore", divide="ignore"):
        return (keep @ v) / np.where(hi - lo > 0, hi - lo, np.nan)


def pair_scores(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``(len(x), len(y))``: 1 where x beats y, 1/2 on a tie, 0 otherwise (the Mann-Whitney kernel)."""
    return (np.sign(np.asarray(x, float)[:, None] - np.asarray(y, float)[None, :]) + 1.0) / 2.0


def weighted_improvement(xs: Sequence[np.ndarray], ys: Sequence[np.ndarray], wxs: Sequence[np.ndarray],
                         wys: Sequence[np.ndarray]) -> np.ndarray:
    """``(reps,)`` unpaired probabilities of improvement: per task the share of weighted run pairs
    (x, y) with x > y (ties half), averaged over tasks; rliable's estimator on each resample."""
    per_task = []
    for x, y, wx, wy in zip(xs, ys, wxs, wys, strict=True):
        s = pair_scores(x, y)
        with np.errstate(invalid="ignore", divide="ignore"):
            per_task.append(np.einsum("ri,ij,rj->r", wx, s, wy) / (wx.sum(1) * wy.sum(1)))
    return np.mean(per_task, axis=0)


def paired_scores(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``(runs,)``: per run, 1 where X beats Y on that run (same demo, same episodes), 1/2 on a tie."""
    return (np.sign(np.asarray(x, float) - np.asarray(y, float)) + 1.0) / 2.0


def paired_improvement(xs: Sequence[np.ndarray], ys: Sequence[np.ndarray]) -> float:
    """The paired probability of improvement: per task the share of runs on which X beats Y (ties
    half), averaged over tasks. Over all pairings of X's runs with Y's (every run of X against every
    run of Y) it is rliable's unpaired estimator; over the runs' own pairs it keeps the pairing."""
    return float(np.mean([paired_scores(x, y).mean() for x, y in zip(xs, ys, strict=True)]))


def weighted_paired_improvement(xs: Sequence[np.ndarray], ys: Sequence[np.ndarray],
                                ws: Sequence[np.ndarray]) -> np.ndarray:
    """``(reps,)`` paired probabilities of improvement, each pair of runs drawn together (counts ``ws``)."""
    return np.mean([weighted_mean(paired_scores(x, y), w) for x, y, w in zip(xs, ys, ws, strict=True)], axis=0)


def percentile_interval(stats: np.ndarray, confidence: float = 0.95) -> tuple[float, float]:
    """The percentile interval of the resampled statistics (NaN resamples, of a task whose drawn
    pretrainings hold none of its runs, left out)."""
    a = (1.0 - confidence) / 2.0
    lo, hi = np.nanquantile(np.asarray(stats, dtype=float), [a, 1.0 - a])
    return float(lo), float(hi)


def variance_components(values: Sequence[float], groups: Sequence[int]) -> tuple[float, float] | None:
    """(between, within): the one-way random-effects variance components of runs grouped by
    pretraining (the ANOVA method of moments, unbalanced groups: between = (MSB - MSW) / n0, clipped
    at 0; within = MSW). None with fewer than two pretrainings or no pretraining holding two runs."""
    x = np.asarray(values, dtype=float)
    g = group_ids(list(groups), list(dict.fromkeys(groups)))
    keys = np.unique(g)
    n, k = len(x), len(keys)
    sizes = np.array([np.sum(g == key) for key in keys])
    if k < 2 or n - k < 1:
        return None
    means = np.array([x[g == key].mean() for key in keys])
    ssb = float(np.sum(sizes * (means - x.mean()) ** 2))
    ssw = float(sum(np.sum((x[g == key] - m) ** 2) for key, m in zip(keys, means, strict=True)))
    msb, msw = ssb / (k - 1), ssw / (n - k)
    n0 = (n - np.sum(sizes ** 2) / n) / (k - 1)
    return max(0.0, (msb - msw) / n0), msw
