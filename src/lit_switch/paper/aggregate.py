"""Aggregates over runs, from rliable (Agarwal et al., NeurIPS 2021).

A run's score is its success rate: the mean over its own episodes (averaged first, so the runs,
not the episodes, are the bootstrap's axis). Per cell: the mean over runs with a 95% interval, the
hull of rliable's stratified-bootstrap percentile interval over runs and the Wilson interval over
the runs' pooled episodes (a floor for the episodes' own uncertainty where the runs agree); a cell
of one run keeps the Wilson interval over its episodes (nothing to resample). Per agent: the IQM
over every task and run. Between agents: rliable's probability of improvement P(X > Y), averaged
over tasks, with its interval. Every bootstrap draws from generators seeded with ``seed``
(``evaluation.metrics.rliable_estimates``), so the same runs always give the same intervals.
"""

from __future__ import annotations

import numpy as np

from lit_switch.evaluation.metrics import rliable_estimates, wilson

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
