"""Crop windows fitted to the expert's phase log (data/crop.py), on hand-made demos."""

from __future__ import annotations

import numpy as np
import pytest

from lit_switch.data.crop import coverage_report, fit_windows, subtask_local
from lit_switch.data.trajectory import Trajectory
from lit_switch.errors import UserError
from lit_switch.kitchen.tasks import CROP_WINDOWS, SUBTASKS


def demo(t_r: dict[str, int], phases: dict[str, dict[str, int]], T: int = 120) -> Trajectory:
    comp = np.zeros((T, len(SUBTASKS)), bool)
    for s, t in t_r.items():
        comp[t, SUBTASKS.index(s)] = True
    return Trajectory(np.zeros((T + 1, 59), np.float32), np.zeros((T, 9), np.float32), comp.sum(1).astype(np.float32),
                      comp, None, tuple(t_r), meta={"phases": phases})


def kettle_demos(n: int = 100) -> list[Trajectory]:
    # the grasp closes 17 steps before the reward (22 in the 100th demo), the approach starts 12
    # steps before that, the release ends 20 steps after the reward
    return [demo({"kettle": 50}, {"kettle": {"plan": 5, "approach": 50 - 29 - (5 if k == 99 else 0),
                                            "contact": 50 - 17 - (5 if k == 99 else 0), "end": 71}})
            for k in range(n)]


def test_fitted_window_covers_the_contact_plus_lead_and_the_release_of_the_quantile():
    w, counts = fit_windows(kettle_demos(), coverage=0.99, lead=8)
    assert counts == {"kettle": 100}
    assert w["kettle"][1] == 20                                  # t_end - 1 - t_r
    assert -30 <= w["kettle"][0] <= -25                          # the 99% quantile of 17 / 22, plus 8
    w_all, _ = fit_windows(kettle_demos(), coverage=1.0, lead=8)
    assert w_all["kettle"] == (-30, 20)
    assert w["microwave"] == CROP_WINDOWS["microwave"]           # no phase log: Table 6
    crops = subtask_local(kettle_demos(3), windows=w_all)
    assert [len(c) for c in crops] == [51] * 3                   # steps 20..70
    assert "phases" not in crops[0].meta
    with pytest.raises(UserError, match="data.crop.lead"):
        fit_windows(kettle_demos(2), lead=-1)


def test_coverage_report_counts_onsets_inside_the_crop():
    rep = coverage_report(kettle_demos(), CROP_WINDOWS)          # Table 6 kettle opens at -15
    assert rep["kettle"]["contact_inside"] == 0.0 and rep["kettle"]["demos"] == 100
    rep = coverage_report(kettle_demos(), {**CROP_WINDOWS, "kettle": (-30, 20)})
    assert rep["kettle"]["contact_inside"] == 1.0 and rep["kettle"]["approach_inside"] == 0.99


def test_bad_coverage_is_refused():
    with pytest.raises(UserError, match="data.crop.coverage"):
        fit_windows(kettle_demos(2), coverage=0.2)
