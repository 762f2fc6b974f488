"""The real expert end to end: `lit-switch data generate preset=smoke`, then stats (about 40 s)."""

from __future__ import annotations

import json

import numpy as np

from lit_switch.cli import main
from lit_switch.data.minari_io import first_completions
from lit_switch.data.store import load_split
from lit_switch.kitchen.tasks import SUBTASKS, TARGET_TASKS, completions_from_object_qpos


def test_smoke_preset_end_to_end(tmp_path, capsys):
    out = tmp_path / "smoke"
    assert main(["data", "generate", "preset=smoke", f"out={out}", "workers=2"]) == 0
    man = json.loads((out / "manifest.json").read_text())
    assert man["splits"]["play"]["episodes"] == 12 and man["splits"]["targets-task1"]["episodes"] == 2
    play = load_split(out, "play")
    for tr in play:   # every listed subtask rewarded, before step 280, and the tail cut
        steps = tr.reward_steps()
        assert set(tr.tasks) <= set(steps) and max(steps[t] for t in tr.tasks) < 280
        assert len(tr) < tr.meta["recorded_steps"] == 320
    assert set(TARGET_TASKS.values()) <= {tr.tasks for tr in play}
    for tr in play:   # the readers' recovery of reward steps from object qpos agrees with the env
        rec = first_completions(completions_from_object_qpos(tr.observations[:, 18:39]))
        got = {s: int(np.flatnonzero(rec[:, j])[0]) for j, s in enumerate(SUBTASKS) if rec[:, j].any()}
        assert {s: got.get(s) for s in tr.tasks} == {s: tr.reward_steps()[s] for s in tr.tasks}
    capsys.readouterr()
    assert main(["data", "stats", str(out), "--json", "--routes", str(tmp_path / "routes.png")]) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert (tmp_path / "routes.png").stat().st_size > 0
    sl = result["splits"]["subtask_local"]
    assert sl["crops"] == 48 and 0 < sl["removed_share"] < 1
    real = result["realism"]  # every generated world reports the block (data/realism.py)
    assert set(real["checks"]) == {"table6_inside", "removed_share", "mean_play_length", "targets_fit",
                                   "route_modes", "expert_bar"}
    assert set(real["table6_inside"]) == set(SUBTASKS) and real["targets_fit"] == 1.0
    assert len(real["expert_bar"]["chains"]) == 7 and real["expert_bar"]["attempts"] >= 22
    assert man["realism"]["checks"] == real["checks"]  # the same block, written at generation
    # a second run finds it complete and does nothing
    assert main(["data", "generate", "preset=smoke", f"out={out}"]) == 0
    assert "nothing to do" in capsys.readouterr().err


def test_real_expert_attempt_is_deterministic():
    from lit_switch.data.generation import _attempt

    job = (None, ("g", 0), TARGET_TASKS["task2"], 12345, 320, "play")
    (_, a, _), (_, b, _) = _attempt(job), _attempt(job)
    assert (a is None) == (b is None)
    if a is not None:
        np.testing.assert_array_equal(a.observations, b.observations)
        np.testing.assert_array_equal(a.actions, b.actions)
