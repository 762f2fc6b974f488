"""Per-agent metrics over episodes, with 95% intervals.

- success rate (all 4 target subtasks done) and ordered-success rate (done in the demo's
  order): Wilson score interval for a binomial proportion (sensible at 0/20 and 20/20, where
  the normal approximation collapses to a point);
- mean reward (target subtasks done, 0-4; the number in parentheses in the paper's tables):
  rliable's percentile bootstrap of the mean, 10,000 resamples from a fixed seed (deterministic).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from lit_switch.evaluation.chain import report as chain_report

Z95 = 1.959963984540054
BOOTSTRAP = 10_000


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of k successes in n trials; it always holds k / n (at 10 of 10 the
    formula's upper end is 1 - 1e-16 in floating point)."""
    if n <= 0:
        return (math.nan, math.nan)
    p = k / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (max(0.0, min(p, centre - half)), min(1.0, max(p, centre + half)))


def rliable_estimates(scores: dict, func, reps: int, seed: int, confidence: float = 0.95):
    """rliable's ``get_interval_estimates`` (stratified bootstrap over runs, percentile intervals),
    drawn from ``numpy.random.RandomState(seed)``, so the same scores always give the same intervals.

    rliable's ``StratifiedBootstrap`` draws its resamples from numpy's global generator
    (``np.random.choice``), whatever ``random_state`` it is given, so the intervals moved by a few
    points from call to call. Here the global generator is seeded for the call and restored after
    it, and arch's own generator gets ``seed`` too. Returns (points, intervals).
    """
    from rliable.library import StratifiedBootstrap, StratifiedIndependentBootstrap

    saved = np.random.get_state()
    np.random.seed(int(seed))
    rs = np.random.RandomState(int(seed))
    try:
        points, intervals = {}, {}
        for key, x in scores.items():
            if isinstance(x, np.ndarray):
                bs, points[key] = StratifiedBootstrap(x, seed=rs), func(x)
            else:
                bs, points[key] = StratifiedIndependentBootstrap(*x, seed=rs), func(*x)
            intervals[key] = bs.conf_int(func, reps=int(reps), size=confidence, method="percentile")
        return points, intervals
    finally:
        np.random.set_state(saved)


def bootstrap_mean(values: Sequence[float], n_boot: int = BOOTSTRAP, seed: int = 0) -> tuple[float, float]:
    """The 95% percentile interval of the mean from rliable's bootstrap (``n_boot`` resamples, seeded)."""
    x = np.asarray(values, dtype=float)
    if len(x) == 0:
        return (math.nan, math.nan)
    _, ci = rliable_estimates({"x": x.reshape(-1, 1)}, lambda m: np.array([m.mean()]), n_boot, seed)
    return (float(ci["x"][0][0]), float(ci["x"][1][0]))


def summarize(episodes: list[dict]) -> dict:
    """Metrics of one agent from its episode dicts (``rollout.Episode.to_dict``)."""
    n = len(episodes)
    succ = sum(bool(e["success"]) for e in episodes)
    ordered = sum(bool(e["ordered"]) for e in episodes)
    rewards = [float(e["reward"]) for e in episodes]
    skill = [int(e["skill_steps"]) for e in episodes]
    lengths = [int(e["length"]) for e in episodes]
    return {
        "episodes": n,
        "success_rate": succ / n if n else math.nan,
        "success_ci95": list(wilson(succ, n)),
        "mean_reward": float(np.mean(rewards)) if n else math.nan,
        "reward_ci95": list(bootstrap_mean(rewards)),
        "ordered_success_rate": ordered / n if n else math.nan,
        "ordered_ci95": list(wilson(ordered, n)),
        "mean_length": float(np.mean(lengths)) if n else math.nan,
        "skill_steps": float(np.mean(skill)) if n else math.nan,
        "skill_share": float(np.sum(skill) / max(1, np.sum(lengths))),
        "switches": float(np.mean([int(e.get("switches", 0)) for e in episodes])) if n else math.nan,
        "chain": chain_report(episodes) if episodes and all("tasks" in e and "completed" in e for e in episodes) else None,
    }
