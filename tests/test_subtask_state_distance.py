"""scripts/subtask_state_distance.py on the fake dataset: the reward index it reports is the
demo's own, the arm distance never exceeds the whole state's, and a task without the subtask is a
one-line error."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import load_script

from lit_switch.config import load_config
from lit_switch.data.store import load_split
from lit_switch.kitchen.tasks import SUBTASKS
from lit_switch.pipelines.finetune import target_demos_of

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "subtask_state_distance.py"


def _script():
    return load_script("subtask_state_distance")


def _run(monkeypatch, capsys, *argv, mod=None):
    mod = mod or _script()
    monkeypatch.setattr(sys, "argv", [str(SCRIPT), *argv])
    rc = mod.main()
    return rc, capsys.readouterr().out.strip().splitlines()


def test_distances_of_task1_bottom_burner(fake_dataset, monkeypatch, capsys):
    out = f"out={fake_dataset}"
    rc, lines = _run(monkeypatch, capsys, "--subtask", "bottom burner", "--before", "20", "--every", "5", "task1", out)
    assert rc == 0
    got = json.loads(lines[-1])["tasks"]["task1"]
    demo = target_demos_of(load_config(["preset=smoke", out, "task=task1"]))[2][0]
    r = int(np.argmax(demo.completions[:, SUBTASKS.index("bottom burner")]))
    assert got["reward_index"] == r
    assert [x["index"] for x in got["rows"]] == list(range(r - 20, r + 1, 5))
    assert all(0 <= x["arm"] <= x["state"] for x in got["rows"])


def test_a_play_crop_as_the_demo_is_at_distance_zero(fake_dataset, monkeypatch, capsys):
    """A demo whose states are in the play crops the script searches is at 0 from them."""
    crop = next(t for t in load_split(fake_dataset, "subtask_local") if "bottom burner" in t.reward_steps())
    mod = _script()
    monkeypatch.setattr(mod, "target_demos_of", lambda cfg: (None, None, [crop]))
    rc, lines = _run(monkeypatch, capsys, "--subtask", "bottom burner", "--every", "3", "task1",
                     f"out={fake_dataset}", mod=mod)
    got = json.loads(lines[-1])["tasks"]["task1"]
    assert rc == 0 and got["reward_index"] == crop.reward_steps()["bottom burner"]
    assert got["rows"] and all(x["state"] == x["arm"] == 0.0 for x in got["rows"])


def test_a_task_without_the_subtask_is_refused(fake_dataset, monkeypatch, capsys):
    with pytest.raises(SystemExit, match="never completes slide cabinet"):
        _run(monkeypatch, capsys, "--subtask", "slide cabinet", "task1", f"out={fake_dataset}")
