"""Aggregates over runs, from rliable (Agarwal et al., NeurIPS 2021), at two levels.

A run's score is its success rate: the mean over its own episodes (averaged first, so the runs,
not the episodes, are the bootstrap's axis). Per cell: the mean over runs with a 95% interval, the
hull of rliable's stratified-bootstrap percentile interval over runs and the Wilson interval over
the runs' pooled episodes (a floor for the episodes' own uncertainty where the runs agree); a cell
of one run keeps the Wilson interval over its episodes (nothing to resample). Per agent: the IQM
over every task and run. Between agents: rliable's probability of improvement P(X > Y), averaged
over tasks, with its interval. Every bootstrap draws from generators seeded with ``seed``
(``evaluation.metrics.rliable_estimates``), so the same runs always give the same intervals.

Those are the one-level intervals (the runs resampled as independent draws). The ``*_levels``
functions give the two-level ones (``paper.levels``: the pretrainings resampled, then the runs
within each), which carry the spread between pretrainings; results.json's ``ci95`` is the two-level
interval and ``ci95_runs`` the one-level one. Both get floors (``floor``): a cell the Wilson
interval over its pooled episodes, an IQM the Wilson interval at its value over the episodes of
the runs it averages (the middle half), a probability of improvement the Wilson interval at its
value over the comparisons it counts (rliable's: every pair of an X run and a Y run of a task; the
paired one: each run's own pair), summed over tasks. So no interval has zero width, however few
runs it rests on (docs/protocol.md, "Floors"), and where runs are many the bootstrap decides.
"""

from __future__ import annotations

import numpy as np

from lit_switch.evaluation.metrics import rliable_estimates, wilson
from lit_switch.paper import levels as L

CONFIDENCE = 0.95


def _interval(scores: dict[str, list[np.ndarray] | np.ndarray], func, reps: int, seed: int) -> dict[str, tuple]:
    point, ci = rliable_estimates(scores, func, reps, seed, CONFIDENCE)
    return {k: (float(np.ravel(point[k])[0]), (float(np.ravel(ci[k][0])[0]), float(np.ravel(ci[k][1])[0])))
            for k in point}


def _mean(x: np.ndarray) -> np.ndarray:
    return np.array([float(np.mean(x))])


def cell_interval(successes: list[float], episodes: list[int], reps: int, seed: int) -> tuple[float, tuple[float, float]]:
    """(mean over runs, 95% interval): the hull of rliable's stratified bootstrap over runs and the
    Wilson interval over the runs' pooled episodes; Wilson over a single run's episodes. The bootstrap
    carries the spread between runs but is [0, 0] when every run scores 0 (at 0 of 50 episodes the
    rate could still be 7%): the Wilson part keeps the episodes' own binomial uncertainty as a floor.
    ``successes``: per-run success rates; ``episodes``: per-run episode counts."""
    ks = [round(s * n) for s, n in zip(successes, episodes, strict=True)]
    pooled = wilson(sum(ks), int(sum(episodes)))
    if len(successes) == 1:
        return float(successes[0]), tuple(float(v) for v in pooled)
    m = np.asarray(successes, dtype=float).reshape(-1, 1)
    mean, (lo, hi) = _interval({"x": m}, _mean, reps, seed)["x"]
    return mean, (min(lo, float(pooled[0])), max(hi, float(pooled[1])))


def iqm(matrices: dict[str, np.ndarray], reps: int, seed: int) -> dict[str, dict]:
    """Per agent, the interquartile mean of its (runs x tasks) matrix with its 95% interval."""
    from rliable import metrics

    got = _interval(matrices, lambda x: np.array([metrics.aggregate_iqm(x)]), reps, seed)
    return {a: {"value": v, "ci95": list(ci)} for a, (v, ci) in got.items()}


def improvement(x: np.ndarray, y: np.ndarray) -> float:
    """rliable's ``metrics.probability_of_improvement`` (P(X_m > Y_m) averaged over tasks m, ties half)
    as one array expression: its Mann-Whitney U over n x m runs is the share of run pairs with
    x > y, plus half the ties (every task has the same pairs, so one mean over all of them is the
    mean over tasks). Equal to rliable's (``tests/test_paper_grid.py``); rliable calls scipy's
    ``mannwhitneyu`` per task, whose overhead kept a full plan's report in the bootstrap for over 15 min."""
    return float(((np.sign(x[:, None, :] - y[None, :, :]) + 1) / 2).mean())


def probability_of_improvement(pairs: dict[str, tuple[np.ndarray, np.ndarray]], reps: int, seed: int) -> dict[str, dict]:
    """Per ``"x>y"``: P(X > Y) over tasks (rliable's estimator and stratified bootstrap) with its 95% interval."""
    got = _interval({k: list(v) for k, v in pairs.items()}, lambda x, y: np.array([improvement(x, y)]), reps, seed)
    return {k: {"value": v, "ci95": list(ci)} for k, (v, ci) in got.items()}


def performance_profiles(matrices: dict[str, np.ndarray], taus: np.ndarray, reps: int,
                         seed: int) -> dict[str, dict[str, list[float]]]:
    """Per agent, rliable's score distribution (the share of runs, over every task, whose success
    exceeds each tau) with its 95% interval: ``{"profile", "lo", "hi"}``, one value per tau.
    (rliable's ``create_performance_profile`` takes no random state, so its bootstrap is called here
    with one.)"""
    from rliable import library as rly

    taus = np.asarray(taus, dtype=float)
    point, ci = rliable_estimates(matrices, lambda x: rly.score_distributions(x, taus), reps, seed, CONFIDENCE)
    return {a: {"profile": [float(v) for v in point[a]], "lo": [float(v) for v in ci[a][0]],
                "hi": [float(v) for v in ci[a][1]]} for a in point}


def floor(value: float, n: float, ci: tuple[float, float]) -> tuple[float, float]:
    """``ci`` widened to hold the Wilson interval of ``value`` over ``n`` trials (none where ``n`` < 1)."""
    if n < 1:
        return float(ci[0]), float(ci[1])
    lo, hi = wilson(round(float(value) * n), int(round(n)))
    return min(float(ci[0]), lo), max(float(ci[1]), hi)


def _rng(seed: int) -> np.random.Generator:
    return np.random.default_rng(int(seed))


def cell_levels(successes: list[float], episodes: list[int], groups: list, reps: int, seed: int) -> dict:
    """A cell at both levels: ``{"mean", "ci95", "ci95_runs"}``. ``ci95``: the two-level bootstrap
    over ``groups`` (each run's pretraining key), ``ci95_runs``: ``cell_interval``'s one-level one;
    both hulled with the Wilson interval over the pooled episodes."""
    mean, runs_ci = cell_interval(successes, episodes, reps, seed)
    universe = sorted(set(groups), key=str)
    if len(successes) == 1:
        return {"mean": mean, "ci95": list(runs_ci), "ci95_runs": list(runs_ci)}
    x = np.asarray(successes, dtype=float)
    (w,) = L.counts([L.group_ids(groups, universe)], len(universe), reps, _rng(seed))
    lo, hi = L.percentile_interval(L.weighted_mean(x, w), CONFIDENCE)
    ks = [round(s * n) for s, n in zip(successes, episodes, strict=True)]
    pooled = wilson(sum(ks), int(sum(episodes)))
    return {"mean": mean, "ci95": [min(lo, pooled[0]), max(hi, pooled[1])], "ci95_runs": list(runs_ci)}


def iqm_levels(mat: np.ndarray, groups: list, episodes: np.ndarray, reps: int, seed: int,
               runs_ci: tuple[float, float] | None = None) -> dict:
    """The IQM of a (runs x tasks) matrix whose rows sit on ``groups`` (one pretraining key per row):
    ``{"value", "ci95", "ci95_runs"}``, two-level and one-level (``runs_ci``: rliable's, from ``iqm``),
    each floored over the episodes of the runs the IQM averages (``episodes``: the matrix's counts)."""
    from rliable import metrics

    value = float(metrics.aggregate_iqm(mat))
    universe = sorted(set(groups), key=str)
    g = L.group_ids(groups, universe)
    ws = L.counts([g] * mat.shape[1], len(universe), reps, _rng(seed))
    stats = L.weighted_iqm(mat.T.ravel(), np.concatenate(ws, axis=1))
    n = float(np.sum(episodes)) / 2.0
    out = {"value": value, "ci95": list(floor(value, n, L.percentile_interval(stats, CONFIDENCE)))}
    if runs_ci is not None:
        out["ci95_runs"] = list(floor(value, n, runs_ci))
    return out


def improvement_levels(x: np.ndarray, y: np.ndarray, gx: list, gy: list, reps: int, seed: int,
                       runs_ci: tuple[float, float] | None = None) -> dict:
    """rliable's unpaired P(X > Y) over the tasks (columns) of two (runs x tasks) matrices:
    ``{"value", "ci95", "ci95_runs"}``, the two-level interval drawing X's and Y's pretrainings and
    runs independently (the two-level form of rliable's independent bootstrap), ``runs_ci``
    rliable's one-level interval; both floored over the run pairs the estimate counts."""
    value = improvement(x, y)
    universe = sorted(set(gx) | set(gy), key=str)
    rng = _rng(seed)
    wx = L.counts([L.group_ids(gx, universe)] * x.shape[1], len(universe), reps, rng)
    wy = L.counts([L.group_ids(gy, universe)] * y.shape[1], len(universe), reps, rng)
    stats = L.weighted_improvement(list(x.T), list(y.T), wx, wy)
    n = float(x.shape[0] * y.shape[0] * x.shape[1])
    out = {"value": value, "ci95": list(floor(value, n, L.percentile_interval(stats, CONFIDENCE)))}
    if runs_ci is not None:
        out["ci95_runs"] = list(floor(value, n, runs_ci))
    return out


def paired_improvement_levels(x: np.ndarray, y: np.ndarray, groups: list, reps: int, seed: int) -> dict:
    """The paired P(X > Y): X and Y on the same runs (row i of both: one demo, one fine-tuning seed,
    one set of episodes), the share of runs on which X beats Y, averaged over tasks (``levels``);
    ``{"value", "ci95", "ci95_runs"}``, each pair of runs resampled together, at two levels and at
    one; both floored over the pairs compared."""
    value = L.paired_improvement(list(x.T), list(y.T))
    universe = sorted(set(groups), key=str)
    g = L.group_ids(groups, universe)
    n = float(x.shape[0] * x.shape[1])
    out = {"value": value}
    for key, levels in (("ci95", 2), ("ci95_runs", 1)):
        ws = L.counts([g] * x.shape[1], len(universe), reps, _rng(seed), levels=levels)
        stats = L.weighted_paired_improvement(list(x.T), list(y.T), ws)
        out[key] = list(floor(value, n, L.percentile_interval(stats, CONFIDENCE)))
    return out


def variance_share(cells: list[tuple[list[float], list]]) -> dict | None:
    """The share of the run-to-run variance that lies between pretrainings, pooled over ``cells``
    (each: its runs' successes and their pretraining keys): the cells' between and within
    components (``levels.variance_components``) summed, ``{"between", "within", "share", "cells"}``,
    the components as the mean per cell. None where no cell has two pretrainings."""
    got = [c for xs, gs in cells if (c := L.variance_components(xs, gs)) is not None]
    if not got:
        return None
    between, within = (float(np.mean(v)) for v in zip(*got, strict=True))
    total = between + within
    return {"between": between, "within": within, "share": between / total if total > 0 else 0.0, "cells": len(got)}


def projected_halfwidth(between: float, within: float, pretrainings: int, runs: int) -> float:
    """The normal-approximation 95% half-width of a cell's mean over ``runs`` runs spread over
    ``pretrainings`` pretrainings, from the variance components: 1.96 sqrt(b / P + w / R)."""
    return float(1.959963984540054 * np.sqrt(between / max(1, pretrainings) + within / max(1, runs)))
