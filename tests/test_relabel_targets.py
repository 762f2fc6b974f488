"""scripts/relabel_targets.py on the fake dataset: the copy keeps every state, changes the target
labels, carries the fingerprint `data generate data.targets.labels=intended` would give, and a
recorder that reaches other states is a one-line error with nothing written."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import fake_recorder, load_script

from lit_switch.data.generation import dataset_spec
from lit_switch.data.store import fingerprint, load_split, read_manifest
from lit_switch.errors import UserError
from lit_switch.kitchen.expert.style import Style


def _script():
    return load_script("relabel_targets")


def labelled_recorder(tasks, seed, *, max_steps=320, arm_std=0.0, style=None):
    """fake_recorder whose intended labels are half its executed actions (the states unchanged)."""
    rec = fake_recorder(tasks, seed, max_steps=max_steps, arm_std=arm_std)
    if style is not None and style.labels == "intended":
        rec.actions = rec.actions * 0.5
    return rec


def test_the_copy_keeps_the_states_and_changes_the_target_labels(fake_dataset, tmp_path):
    dst = tmp_path / "intended"
    summary = _script().relabel_dataset(fake_dataset, dst, recorder=labelled_recorder)
    man = read_manifest(dst)
    assert man["spec"]["style"]["targets"]["labels"] == "intended"
    want = dataset_spec(seed=0, play_demos=12, sets=6, max_steps=200, target_demos=2,
                        target_style={**Style().to_dict(), "labels": "intended"})  # the fake's: the default
    assert {k: v for k, v in man["spec"].items() if k != "expert"} == {k: v for k, v in want.items() if k != "expert"}
    assert man["fingerprint"] == fingerprint(man["spec"]) != read_manifest(fake_dataset)["fingerprint"]
    assert sorted(summary) == [f"targets-task{i}" for i in range(1, 6)]
    for split in summary:
        old, new = load_split(fake_dataset, split), load_split(dst, split)
        assert len(old) == len(new) == 2
        for o, n in zip(old, new, strict=True):
            np.testing.assert_array_equal(n.observations, o.observations)
            np.testing.assert_allclose(n.actions, 0.5 * o.actions, rtol=1e-6)
            assert n.meta["seed"] == o.meta["seed"]
    play_old, play_new = load_split(fake_dataset, "play"), load_split(dst, "play")
    assert all(np.array_equal(a.actions, b.actions) for a, b in zip(play_old, play_new, strict=True))


def test_other_states_are_refused_and_nothing_is_written(fake_dataset, tmp_path):
    def drifting(tasks, seed, **kw):
        rec = fake_recorder(tasks, seed + 1, max_steps=kw["max_steps"])
        return rec

    dst = tmp_path / "intended"
    with pytest.raises(UserError, match="other states"):
        _script().relabel_dataset(fake_dataset, dst, recorder=drifting)
    assert not dst.exists() and list(tmp_path.iterdir()) == []


def test_an_existing_folder_or_a_relabelled_source_is_refused(fake_dataset, tmp_path):
    mod = _script()
    with pytest.raises(UserError, match="exists"):
        mod.relabel_dataset(fake_dataset, tmp_path, recorder=labelled_recorder)
    dst = tmp_path / "once"
    mod.relabel_dataset(fake_dataset, dst, recorder=labelled_recorder)
    with pytest.raises(UserError, match="already carry intended"):
        mod.relabel_dataset(dst, tmp_path / "twice", recorder=labelled_recorder)
