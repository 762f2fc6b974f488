"""Two-level intervals, the paired probability of improvement, floors, variance shares and pooled bases.

Pure math against hand-computed values and rliable's own estimators; no env, no torch."""

import itertools
import json
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.stats import trim_mean

from lit_switch.errors import UserError
from lit_switch.evaluation.metrics import wilson
from lit_switch.paper import aggregate as A
from lit_switch.paper import levels as L
from lit_switch.paper import pool as P

BOOT = SimpleNamespace(reps=400, seed=0)


def test_weighted_iqm_is_rliables_iqm_on_the_expanded_resample():
    rng = np.random.default_rng(0)
    x = rng.integers(0, 11, 13) / 10
    w = rng.integers(0, 4, (60, 13))
    w[0] = 1  # the sample itself
    want = [trim_mean(np.repeat(x, wi), 0.25) if wi.sum() else np.nan for wi in w]
    np.testing.assert_allclose(L.weighted_iqm(x, w), want, equal_nan=True)


def test_two_level_counts_share_the_drawn_pretrainings_across_tasks():
    g = np.array([0, 1, 0, 1, 0])  # run r on pretraining r mod 2
    c1, c2 = L.counts([g, g], 2, 300, np.random.default_rng(1))
    for c in (c1, c2):
        assert c.shape == (300, 5)
    # a pretraining drawn k times contributes k x its runs' count, the same k in every task
    k1 = c1[:, g == 0].sum(1) / 3
    assert np.array_equal(k1, c2[:, g == 0].sum(1) / 3) and set(np.unique(k1)) <= {0, 1, 2}
    assert np.array_equal(c1[:, g == 1].sum(1) / 2, 2 - k1)
    (one,) = L.counts([g], 2, 300, np.random.default_rng(1), levels=1)
    assert np.all(one.sum(1) == 5) and (one[:, g == 0].sum(1) != 3).any()  # runs alone: pretrainings not kept whole


def test_the_two_level_interval_carries_the_spread_between_pretrainings():
    runs, eps = [1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0], [10] * 8
    split = A.cell_levels(runs, eps, [0, 1] * 4, 2000, 0)  # each pretraining's runs all alike
    assert split["mean"] == 0.5
    assert split["ci95"][0] == 0.0 and split["ci95"][1] == 1.0  # two pretrainings: either may be drawn twice
    assert split["ci95_runs"][0] > 0.1 and split["ci95_runs"][1] < 0.9  # eight independent runs
    mixed = A.cell_levels(runs, eps, [0, 0, 1, 1] * 2, 2000, 0)  # pretrainings alike: no wider than runs alone
    assert mixed["ci95"][1] - mixed["ci95"][0] <= split["ci95_runs"][1] - split["ci95_runs"][0] + 0.1
    one = A.cell_levels(runs, eps, [7] * 8, 2000, 0)  # one pretraining: the levels agree
    assert one["ci95"] == pytest.approx(one["ci95_runs"], abs=0.051)
    assert A.cell_levels(runs, eps, [0, 1] * 4, 2000, 0) == split  # seeded


def test_the_paired_estimate_is_rliables_over_every_pairing_and_keeps_the_pairing_otherwise():
    from rliable import metrics

    rng = np.random.default_rng(3)
    x, y = rng.integers(0, 11, (4, 3)) / 10, rng.integers(0, 11, (4, 3)) / 10
    want = metrics.probability_of_improvement(x, y)
    over_pairings = np.mean([L.paired_improvement(list(x.T), list(y[list(p)].T))
                             for p in itertools.permutations(range(4))])
    assert over_pairings == pytest.approx(want, abs=1e-12)
    ix, iy = np.meshgrid(range(4), range(4), indexing="ij")  # every run of X against every run of Y
    assert L.paired_improvement(list(x[ix.ravel()].T), list(y[iy.ravel()].T)) == pytest.approx(want, abs=1e-12)
    # runs that differ a lot from each other, X a little above Y on each: paired says so, unpaired cannot
    base = np.linspace(0.0, 0.9, 10)[:, None]
    xx, yy = base + 0.1, base
    paired = A.paired_improvement_levels(xx, yy, list(range(10)), 500, 0)
    unpaired = A.improvement_levels(xx, yy, list(range(10)), list(range(10)), 500, 0)
    assert paired["value"] == 1.0 and paired["ci95"][0] > 0.69
    assert 0.5 < unpaired["value"] < 0.6 and unpaired["ci95"][0] < 0.5


def test_no_aggregate_interval_has_zero_width():
    ones, zeros = np.ones((3, 1)), np.zeros((3, 1))
    poi = A.improvement_levels(ones, zeros, [0, 1, 0], [0, 1, 0], 300, 0, runs_ci=(1.0, 1.0))
    assert poi["value"] == 1.0 and poi["ci95"] == pytest.approx([wilson(9, 9)[0], 1.0])  # 3 x 3 run pairs
    assert poi["ci95_runs"] == poi["ci95"]
    paired = A.paired_improvement_levels(ones, zeros, [0, 1, 0], 300, 0)
    assert paired["ci95"] == pytest.approx([wilson(3, 3)[0], 1.0])  # 3 pairs
    iqm = A.iqm_levels(np.zeros((5, 1)), [0, 1, 0, 1, 0], np.full((5, 1), 10), 300, 0, runs_ci=(0.0, 0.0))
    assert iqm["value"] == 0.0 and iqm["ci95"][1] == pytest.approx(wilson(0, 25)[1]) and wilson(0, 25)[1] > 0.1  # the middle half
    assert A.floor(0.5, 0, (0.4, 0.6)) == (0.4, 0.6)  # nothing to floor over


def test_variance_components_against_hand_computed_values():
    assert L.variance_components([1, 1, 0, 0], ["a", "a", "b", "b"]) == (0.5, 0.0)  # MSB 1, MSW 0, n0 2
    b, w = L.variance_components([1, 0, 1, 0], ["a", "a", "b", "b"])  # MSB 0, MSW 1/2: between clipped at 0
    assert b == 0.0 and w == pytest.approx(0.5)
    assert L.variance_components([1, 0, 1], [None, None, None]) is None  # one pretraining
    share = A.variance_share([([1, 1, 0, 0], [0, 0, 1, 1]), ([1, 0, 1, 0], [0, 0, 1, 1])])
    assert share == {"between": 0.25, "within": 0.25, "share": 0.5, "cells": 2}
    assert A.projected_halfwidth(0.25, 0.25, 4, 4) == pytest.approx(1.959963984540054 * np.sqrt(0.125))


def _base(seed: int, gcbc: list[float], vae: list[float], preset="default", declared="switch_vae") -> dict:
    def cell(xs):
        return {"runs": [{"run": r, "pretrain_seed": (None if (seed, r % 2) == (0, 0) else 1000 * seed + r % 2),
                          "demo": r, "finetune_seed": 1000 * seed + r, "run_id": f"{seed}-{r}", "success": x,
                          "reward": 4 * x, "episodes": 10} for r, x in enumerate(xs)],
                "mean": float(np.mean(xs)), "ci95": [0, 1], "reward": 0.0, "episodes": 10 * len(xs)}
    row = {"gcbc": cell(gcbc), "fist": cell([0.5] * len(gcbc)), "switch_vae": cell(vae), "replay": cell([0.0] * len(gcbc))}
    return {"preset": preset, "world": "w", "commits": ["c"], "protocol": {"seed": seed, "runs": len(gcbc), "pretrainings": 2,
                                                                          "episodes": 10, "declared": declared},
            "tables": {"table2": {"task1": row}, "table4": {"task4": row}}}


def test_pooled_bases_hold_every_run_and_recompute_every_interval():
    a, b = _base(0, [1.0, 0.9, 1.0, 0.8, 1.0], [0.9] * 5), _base(1, [0.2, 0.4, 0.0, 0.3, 0.1], [0.6] * 5)
    got = P.pool([b, a], BOOT)  # any order: base 0 first
    assert got["bases"] == [0, 1] and got["protocol"]["runs"] == 10 and got["protocol"]["pretrainings"] == 4
    c = got["tables"]["table2"]["task1"]["gcbc"]
    assert len(c["runs"]) == 10 and c["mean"] == pytest.approx(0.57)
    assert {e["base"] for e in c["runs"]} == {0, 1} and c["ci95"][0] < c["ci95_runs"][0]  # the bases' spread
    assert got["per_base"]["1"]["table2"]["task1"]["gcbc"] == pytest.approx(0.2)
    agg = got["aggregates"]
    assert set(agg["probability_of_improvement"]) == {"switch_vae>gcbc", "switch_vae>fist"}
    assert agg["paired_probability_of_improvement"]["switch_vae>fist"]["value"] == 1.0
    assert agg["variance_share"]["tables2+4"]["share"] > 0.5  # the bases' pretrainings differ most
    assert "replay" in agg["iqm"] and agg["best_switch"] == {"task1": "switch_vae", "task4": "switch_vae"}
    assert P.restat(a, BOOT)["tables"]["table2"]["task1"]["gcbc"]["ci95_runs"]


def test_pooling_refuses_bases_that_cannot_pool(tmp_path):
    a = _base(0, [1.0] * 5, [1.0] * 5)
    with pytest.raises(UserError, match="repeat"):
        P.pool([a, a], BOOT)
    with pytest.raises(UserError, match="presets"):
        P.pool([a, _base(1, [1.0] * 5, [1.0] * 5, preset="human")], BOOT)
    with pytest.raises(UserError, match="declare different"):
        P.pool([a, _base(1, [1.0] * 5, [1.0] * 5, declared="switch_cls")], BOOT)
    with pytest.raises(UserError, match="is not a file"):
        P.load([tmp_path / "nothing"])
    (tmp_path / "results.json").write_text("{")
    with pytest.raises(UserError, match="is not JSON"):
        P.load([tmp_path])
    (tmp_path / "results.json").write_text("[]")
    with pytest.raises(UserError, match="has no 'tables'"):
        P.load([tmp_path])


def test_pool_true_writes_the_pooled_report_and_leaves_a_readme_outside_the_project_alone(tmp_path):
    from lit_switch.pipelines.paper import paper

    for seed, name in ((0, "b0"), (1, "b1")):
        (tmp_path / name).mkdir()
        (tmp_path / name / "results.json").write_text(json.dumps(_base(seed, [1.0, 0.5] * 2 + [1.0], [0.8] * 5)))
    got = paper(["pool=true", f"paper.bases=[{tmp_path / 'b0'},{tmp_path / 'b1'},{tmp_path / 'b2'}]",
                 "paper.bootstrap.reps=100"])  # b2 holds no results yet: pooled without it
    assert got == tmp_path / "b0" / "pooled.md"
    pooled = json.loads((tmp_path / "b0" / "pooled.json").read_text())
    assert pooled["bases"] == [0, 1] and pooled["protocol"]["runs"] == 10
    text = got.read_text()
    assert "| task1 | GCBC | 80% [" in text and "## Between pretrainings" in text and "paired, two-level" in text
    with pytest.raises(UserError, match="paper.bases is empty"):
        paper(["pool=true", "preset=smoke"])
    with pytest.raises(UserError, match="holds a results.json"):
        paper(["pool=true", f"paper.bases=[{tmp_path / 'b2'}]"])
