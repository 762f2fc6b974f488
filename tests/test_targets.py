"""Target tasks and demos: any 4-subtask sequence, demo files, the expert's cached recordings."""

from __future__ import annotations

import pytest
from conftest import fake_recorder
from test_data_readers import write_d4rl

from lit_switch.data.targets import (
    CACHE_DIR,
    custom_target_seed,
    demo_fingerprint,
    from_file,
    target_demos,
)
from lit_switch.errors import UserError
from lit_switch.kitchen.tasks import TARGET_TASKS, resolve_task


def test_resolve_task_names_every_spelling_the_same_way():
    seq = ("microwave", "bottom burner", "top burner", "slide cabinet")
    assert resolve_task("task3") == ("task3", TARGET_TASKS["task3"])
    assert resolve_task("MW-BB-TB-SC") == ("MW-BB-TB-SC", seq)
    assert resolve_task("microwave,bottom burner,top burner,slide cabinet") == ("MW-BB-TB-SC", seq)
    assert resolve_task(["microwave", "BB", "top burner", "sc"]) == ("MW-BB-TB-SC", seq)
    assert resolve_task("MW-K-BB-HC")[0] == "task1"          # the paper's name wins
    for bad, msg in (("task9", "unknown target task"), ("MW-MW-K-BB", "repeats microwave"),
                     ("MW-K-BB", "has 3 subtasks"), ("MW-K-BB-oven", "unknown subtask"), (None, "no target task")):
        with pytest.raises(UserError, match=msg):
            resolve_task(bad)


def test_custom_target_seeds_are_their_own_stream():
    a = custom_target_seed(0, ("microwave", "kettle", "bottom burner", "hinge cabinet"), 0)
    b = custom_target_seed(0, ("kettle", "microwave", "bottom burner", "hinge cabinet"), 0)
    assert a != b and 3 * 10**6 <= a < 4 * 10**6 and 3 * 10**6 <= b < 4 * 10**6
    assert custom_target_seed(1, ("microwave", "kettle", "bottom burner", "hinge cabinet"), 5) == 10**7 + a + 5


def test_generated_targets_split_and_demos_count(fake_dataset):
    got = target_demos(fake_dataset, "task1", TARGET_TASKS["task1"], 2, demo_path=None, seed=0, arm_std=0.1)
    assert len(got) == 2 and got[0].tasks == TARGET_TASKS["task1"]
    assert target_demos(fake_dataset, "task1", TARGET_TASKS["task1"], 1, demo_path=None, seed=0,
                        arm_std=0.1)[0].actions.tobytes() == got[0].actions.tobytes()
    with pytest.raises(UserError, match="demos=3 but .* holds 2"):
        target_demos(fake_dataset, "task1", TARGET_TASKS["task1"], 3, demo_path=None, seed=0, arm_std=0.1)


def test_other_sequence_is_recorded_once_then_read_from_the_cache(tmp_path, fake_dataset):
    import shutil

    folder = tmp_path / "ds"
    shutil.copytree(fake_dataset, folder)
    seq = ("slide cabinet", "microwave", "kettle", "light switch")
    calls = []

    def recorder(tasks, seed, **kw):
        calls.append(seed)
        return fake_recorder(tasks, seed, max_steps=kw.get("max_steps", 320))

    got = target_demos(folder, "SC-MW-K-LS", seq, 2, demo_path=None, seed=0, arm_std=0.1, max_steps=200, recorder=recorder)
    assert len(got) == 2 and got[0].tasks == seq and len(calls) == 2
    assert all(3 * 10**6 <= s < 4 * 10**6 for s in calls)
    assert len(list((folder / CACHE_DIR).glob("SC-MW-K-LS-*.npz"))) == 1

    def refuse(*a, **k):
        raise AssertionError("recorded again instead of reading the cache")

    refuse.__name__ = "recorder"  # the cache is keyed by the recorder's name (expert vs a stand-in)

    again = target_demos(folder, "SC-MW-K-LS", seq, 2, demo_path=None, seed=0, arm_std=0.1, max_steps=200, recorder=refuse)
    assert demo_fingerprint(again) == demo_fingerprint(got)
    other = target_demos(folder, "SC-MW-K-LS", seq, 1, demo_path=None, seed=0, arm_std=0.05, max_steps=200, recorder=recorder)
    assert len(calls) == 3 and len(other) == 1                 # another arm_std is another recording
    run_seed = target_demos(folder, "SC-MW-K-LS", seq, 2, demo_path=None, seed=1, arm_std=0.1, max_steps=200,
                            recorder=refuse)                  # the run's seed (a fine-tuning seed) keeps the demo
    assert demo_fingerprint(run_seed) == demo_fingerprint(got)


def test_demo_file_keeps_only_demos_of_the_sequence(tmp_path):
    write_d4rl(tmp_path / "k.hdf5")                     # demo 0 does microwave then kettle
    got = from_file(str(tmp_path / "k.hdf5"), ("microwave", "kettle"))
    assert len(got) == 1 and len(got[0]) == 49
    with pytest.raises(UserError, match=r"holds no demo of K-MW \(it holds: MW-K \(1\)\)"):
        from_file(str(tmp_path / "k.hdf5"), ("kettle", "microwave"))


def test_the_test_protocol_reads_held_out_demos_of_their_own_seeds_each_cached(tmp_path, fake_dataset):
    import shutil

    from lit_switch.data.protocol import heldout_demo_seeds

    folder = tmp_path / "ds"
    shutil.copytree(fake_dataset, folder)
    seq = TARGET_TASKS["task1"]
    calls = []

    def recorder(tasks, seed, **kw):
        calls.append(seed)
        return fake_recorder(tasks, seed % 1000, max_steps=kw.get("max_steps", 320))

    def read(first, n, test_seed=0, rec=recorder):
        return target_demos(folder, "task1", seq, n, demo_path=None, seed=0, arm_std=0.1, max_steps=200, recorder=rec,
                            first=first, protocol="test", test_seed=test_seed)

    two = read(3, 2)
    assert calls == [heldout_demo_seeds(0, "MW-K-BB-HC", 3)[0], heldout_demo_seeds(0, "MW-K-BB-HC", 4)[0]]
    split = target_demos(folder, "task1", seq, 2, demo_path=None, seed=0, arm_std=0.1, max_steps=200)
    assert not {demo_fingerprint([d]) for d in two} & {demo_fingerprint([d]) for d in split}  # not the dataset's demos
    assert len(list((folder / CACHE_DIR).glob("test-MW-K-BB-HC-*.npz"))) == 2   # one cache file per demo

    def refuse(*a, **k):
        raise AssertionError("recorded again instead of reading the cache")

    refuse.__name__ = "recorder"
    assert demo_fingerprint(read(4, 1, rec=refuse)) == demo_fingerprint(two[1:])  # demo 4 alone: the same demo
    read(3, 1, test_seed=1)
    assert calls[-1] == heldout_demo_seeds(1, "MW-K-BB-HC", 3)[0]                   # another base: another demo
    with pytest.raises(UserError, match=r"demos=1 from demo_index=2 but .* holds 2 demo\(s\) of MW-K-BB-HC: use "
                                        r"demo_index \+ demos <= 2"):
        target_demos(folder, "task1", seq, 1, demo_path=None, seed=0, arm_std=0.1, max_steps=200, first=2)
