"""The interval arithmetic of the evaluation (values checked by hand / against the textbook)."""

from __future__ import annotations

import pytest

from lit_switch.evaluation.metrics import bootstrap_mean, summarize, wilson


def test_wilson_interval_known_values():
    lo, hi = wilson(0, 20)
    assert lo == 0.0 and hi == pytest.approx(0.1611, abs=1e-4)      # z^2 / (n + z^2)
    lo, hi = wilson(20, 20)
    assert lo == pytest.approx(0.8389, abs=1e-4) and hi == 1.0
    lo, hi = wilson(10, 20)
    assert lo == pytest.approx(0.2993, abs=1e-4) and hi == pytest.approx(0.7007, abs=1e-4)
    lo, hi = wilson(7, 20)                                            # 0.35: [0.181, 0.567]
    assert lo == pytest.approx(0.1812, abs=1e-3) and hi == pytest.approx(0.5671, abs=1e-3)


def test_bootstrap_mean_is_deterministic_and_brackets_the_mean():
    assert bootstrap_mean([3, 3, 3]) == (3.0, 3.0)
    x = [0, 4] * 10
    a, b = bootstrap_mean(x), bootstrap_mean(x)
    assert a == b
    assert a[0] < 2.0 < a[1] and 0.9 < a[0] < 1.5 and 2.5 < a[1] < 3.1   # sd 2, n 20: 2 +- 0.88


def test_summarize_counts_success_order_and_skill_share():
    eps = [{"success": True, "ordered": True, "reward": 4, "skill_steps": 10, "length": 100},
           {"success": True, "ordered": False, "reward": 4, "skill_steps": 0, "length": 150},
           {"success": False, "ordered": False, "reward": 2, "skill_steps": 30, "length": 280},
           {"success": False, "ordered": False, "reward": 0, "skill_steps": 0, "length": 280}]
    m = summarize(eps)
    assert m["success_rate"] == 0.5 and m["ordered_success_rate"] == 0.25
    assert m["mean_reward"] == 2.5 and m["mean_length"] == pytest.approx(202.5)
    assert m["skill_share"] == pytest.approx(40 / 810)
    assert m["success_ci95"] == list(wilson(2, 4))
    assert m["switches"] == 0.0  # episodes written before the count: none recorded
    assert summarize([{**e, "switches": k} for e, k in zip(eps, (4, 0, 7, 1), strict=True)])["switches"] == 3.0


def test_an_episode_counts_its_changes_of_policy():
    from lit_switch.agents.base import Trace
    from lit_switch.evaluation.episode import Episode

    tr = Trace(policy=["gcbc", "skill", "skill", "gcbc", "skill", "skill"], score=[0.0] * 6, index=[0] * 6, goal=[0] * 6)
    assert Episode("switch_cls", 0, ("kettle",), [], 6, tr).switches == 3
    assert Episode("switch_cls", 0, ("kettle",), [], 3, tr).to_dict()["switches"] == 1  # only within the episode


def test_a_wilson_interval_holds_its_proportion_at_every_count():
    for n in range(1, 41):
        for k in (0, n // 2, n):
            lo, hi = wilson(k, n)
            assert 0.0 <= lo <= k / n <= hi <= 1.0, (k, n)  # 10 of 10 gave an upper end of 1 - 1e-16


def test_the_bootstrap_intervals_repeat_and_leave_numpys_global_generator_as_it_was():
    """rliable resamples from numpy's global generator whatever random_state it is given: the
    intervals moved by a few points between calls until rliable_estimates seeded it."""
    import numpy as np

    from lit_switch.paper.aggregate import cell_interval, probability_of_improvement

    runs = [0.7, 0.4, 1.0, 0.8, 0.1]
    first = cell_interval(runs, [10] * 5, 2000, 0)
    np.random.seed(123)
    before = np.random.get_state()[1].copy()
    again = [cell_interval(runs, [10] * 5, 2000, 0) for _ in range(5)]
    assert all(a == first for a in again)
    assert np.array_equal(np.random.get_state()[1], before)  # the caller's stream is untouched
    x, y = np.random.default_rng(1).random((5, 3)), np.random.default_rng(2).random((5, 3))
    p = [probability_of_improvement({"x>y": (x, y)}, 500, 0) for _ in range(3)]
    assert p[0] == p[1] == p[2]
