"""The closed-loop probe (evaluation/probe.py, pipelines/probe.py) and the evaluation's start modes."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lit_switch.cli import main
from lit_switch.config import load_config
from lit_switch.data.trajectory import Trajectory
from lit_switch.errors import UserError
from lit_switch.evaluation.callback import eval_seeds
from lit_switch.evaluation.probe import dev_seeds, probe_starts
from lit_switch.kitchen.tasks import SUBTASKS
from lit_switch.pipelines.evaluate import evaluate
from lit_switch.registry.store import client
from lit_switch.stages.resolve import evaluate_spec, probe_spec

TASKS = ("microwave", "kettle")


def demo(t_r: dict[str, int], T: int = 200) -> Trajectory:
    comp = np.zeros((T, len(SUBTASKS)), bool)
    for s, t in t_r.items():
        comp[t, SUBTASKS.index(s)] = True
    return Trajectory(np.zeros((T + 1, 59), np.float32), np.zeros((T, 9), np.float32), comp.sum(1).astype(np.float32),
                      comp, None, tuple(t_r))


def test_each_subtask_starts_before_its_window_never_before_the_previous_reward():
    d = demo({"microwave": 40, "kettle": 60})
    windows = {"microwave": (-25, 14), "kettle": (-30, 20)}
    mw, k = probe_starts(d, TASKS, windows, lead=5, budget_factor=2.0, min_budget=10)
    assert (mw.start, mw.reward, mw.budget) == (10, 40, 62)           # 40 - 25 - 5; 2 x 31 steps
    assert (k.start, k.reward, k.budget) == (41, 60, 40)              # not before the microwave's reward + 1
    with pytest.raises(UserError, match="does not complete kettle"):
        probe_starts(demo({"microwave": 40}), TASKS, windows, 5, 2.0, 10)


def test_the_transit_probe_starts_each_subtask_after_the_previous_reward():
    d = demo({"microwave": 40, "kettle": 90})
    windows = {"microwave": (-25, 14), "kettle": (-15, 20)}
    mw, k = probe_starts(d, TASKS, windows, lead=0, budget_factor=2.0, min_budget=10, mode="transits")
    assert (mw.start, mw.budget) == (0, 82)    # from the demo's first state: the approach is in the trial
    assert (k.start, k.budget) == (41, 100)    # the transit from the microwave, not the kettle's window (75)
    sub = probe_starts(d, TASKS, windows, lead=0, budget_factor=2.0, min_budget=10)
    assert sub[1].start == 75 and sub[0].start == 15
    with pytest.raises(UserError, match="probe.mode=chains: give subtasks"):
        probe_spec(load_config(["probe.mode=chains"]))


def test_development_and_evaluation_seeds_are_disjoint():
    ev, dev = set(eval_seeds(0, 50)), set(eval_seeds(0, 50, "development"))
    probe = {s for g in range(1, 5) for s in dev_seeds(0, g, 50)}
    assert not ev & dev and not ev & probe and not dev & probe and len(probe) == 200


def test_probe_cli_prints_the_table_and_one_json_line(pretrained, fake_dataset, capsys):
    pretrained()  # the smoke models in this test's store
    args = ["probe", "preset=smoke", f"out={fake_dataset}", "task=task1", "demos=0", "agents=[replay,gcbc]",
            "trials=2", "probe.min_budget=3", "probe.budget_factor=0.05", "evaluate.workers=1",
            "trainer.progress_bar=false", "workers=1", "--json"]
    assert main(args) == 0
    out = capsys.readouterr().out.strip().splitlines()
    res = json.loads(out[-1])
    subtasks = ["microwave", "kettle", "bottom burner", "hinge cabinet"]
    assert res["task"] == "task1" and res["trials"] == 2
    assert list(res["agents"]) == ["replay", "gcbc", "fist_mean", "fist_oracle"]  # + the diagnostic rows
    for cells in res["agents"].values():
        assert list(cells) == subtasks
        for c in cells.values():
            lo, hi = c["success_ci95"]
            assert c["trials"] == 2 and 0 <= lo <= c["success_rate"] <= hi <= 1
    assert any(line.startswith("| agent | microwave |") for line in out)
    arts = {a.path for a in client(pretrained()).list_artifacts(res["run_id"], "probe")}
    assert arts == {"probe/probe.json", "probe/table.md", "probe/probe.png"}


def test_probe_refuses_bad_settings(pretrained):
    from lit_switch.pipelines.probe import probe

    with pytest.raises(UserError, match="trials=0"):
        probe(probe_spec(pretrained("trials=0")))
    with pytest.raises(UserError, match="probe.budget_factor"):
        probe(probe_spec(pretrained("probe.budget_factor=0")))


def test_evaluation_from_the_demos_start_on_the_development_stream(pretrained):
    res = evaluate(evaluate_spec(pretrained("demos=0", "agents=[replay]", "evaluate.start=demo", "evaluate.start_std=0.0",
                              "evaluate.stream=development")))
    assert res["start"] == "demo" and res["stream"] == "development" and res["arm_std"] == 0.0
    with pytest.raises(UserError, match="evaluate.start="):
        evaluate(evaluate_spec(pretrained("demos=0", "evaluate.start=nowhere")))
