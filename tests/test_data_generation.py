"""Generation: planning, seeds, determinism, atomic write and re-runs (with a fake expert)."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from lit_switch.data import generation as gen
from lit_switch.data.store import available_splits, load_split, read_manifest
from lit_switch.errors import UserError
from lit_switch.kitchen.tasks import SUBTASKS, TARGET_TASKS, canonical_chains, parse_sequence


def fake_record(tasks, seed, *, max_steps=320, noise=0.05, arm_std=0.0):
    """A stand-in for kitchen.expert.record_episode: rewards at 30 + 50k + seed % 7; every 5th fails."""
    rng = np.random.default_rng(seed)
    T = max_steps
    comp = np.zeros((T, len(SUBTASKS)), dtype=bool)
    steps = {}
    for k, t in enumerate(tasks):
        steps[t] = 30 + 50 * k + seed % 7
        comp[steps[t], SUBTASKS.index(t)] = True
    return SimpleNamespace(
        observations=rng.normal(size=(T + 1, 59)).astype(np.float32),
        actions=rng.uniform(-1, 1, (T, 9)).astype(np.float32),
        rewards=comp.sum(1).astype(np.float32), completions=comp,
        object_state=rng.normal(size=(T + 1, 21)).astype(np.float32),
        tasks=tuple(tasks), seed=seed, reward_steps=steps, success=seed % 5 != 4, held=False, length=T)


SPEC = gen.dataset_spec(seed=3, play_demos=14, sets=7, max_steps=320, target_demos=2)


def test_episode_seeds_are_disjoint_across_streams():
    play = {gen.episode_seed(3, gen.PLAY_STREAM, g, a) for g in range(35) for a in range(200)}
    targ = {gen.episode_seed(3, gen.TARGET_STREAM, g, a) for g in range(1, 6) for a in range(200)}
    assert not play & targ and len(play) == 35 * 200
    assert gen.episode_seed(3, 1, 2, 5) == 31020005


def test_plan_sets_includes_targets_and_is_seeded():
    a = gen.plan_sets(0, 24)
    assert len(a) == len(set(a)) == 24
    assert set(TARGET_TASKS.values()) <= set(a)
    assert all(c in canonical_chains(4) for c in a)
    assert a == gen.plan_sets(0, 24) and a != gen.plan_sets(1, 24)
    assert gen.plan_sets(0, 5) == sorted(TARGET_TASKS.values(), key=canonical_chains(4).index)
    with pytest.raises(UserError, match="out of range"):
        gen.plan_sets(0, 4)
    with pytest.raises(UserError, match="unknown subtask 'oven'"):
        gen.plan_sets(0, 6, ["microwave,kettle,oven,hinge cabinet"])
    with pytest.raises(UserError, match="repeats kettle"):
        gen.plan_sets(0, 6, ["MW-K-K-HC"])


def test_plan_sets_draws_no_second_order_of_a_chains_set():
    chains = ["TB-SC-LS-HC", "K-SC-BB-HC"]
    for seed in range(20):
        a = gen.plan_sets(seed, 24, chains)
        assert len({frozenset(c) for c in a}) == 24, seed
        assert a[-2:] == [parse_sequence(c) for c in chains]
    with pytest.raises(UserError, match="use 7..35"):
        gen.plan_sets(0, 36, chains)


def test_spread_is_even():
    assert gen.spread(10, 4) == [3, 3, 2, 2]
    assert gen.spread(600, 24) == [25] * 24


def test_record_groups_keeps_first_successes_in_attempt_order():
    g = gen.Group("x", TARGET_TASKS["task1"], gen.TARGET_STREAM, 1, 6)
    got, used = gen.record_groups([g], 0, max_steps=320, workers=1, recorder=fake_record)
    got = got["x"]
    assert used == {"x": 7}
    seeds = [t.meta["seed"] for t in got]
    # attempts 0..6 of group 1 in stream 1: seed 1010000 + a; a=4 fails (seed % 5 == 4) -> skip
    want = [s for s in (gen.episode_seed(0, 1, 1, a) for a in range(10)) if s % 5 != 4][:6]
    assert seeds == want


def test_play_demo_is_cut_after_last_post_window():
    rec = fake_record(TARGET_TASKS["task1"], 9)  # rewards 30, 80, 130, 180 (+ 9 % 7); hinge post 9
    tr = gen.record_to_trajectory(rec, "play")
    assert len(tr) == 182 + 9 + 1 and tr.meta["recorded_steps"] == 320
    assert tr.reward_steps()["hinge cabinet"] == 182


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    out = tmp_path_factory.mktemp("d") / "smoke"
    path, made = gen.generate_dataset(out, SPEC, workers=1, preset="t", recorder=fake_record)
    return path, made


def test_generate_writes_all_splits(generated):
    out, made = generated
    assert made and (out / "manifest.json").is_file()
    assert not list(out.parent.glob(".*partial*"))
    splits = available_splits(out)
    assert {"play", "subtask_local"} | {f"ideal-{t}" for t in TARGET_TASKS} | {f"targets-{t}" for t in TARGET_TASKS} == set(splits)
    play = load_split(out, "play")
    assert len(play) == 14 and all(len(set(t.tasks)) == 4 for t in play)
    assert len({t.tasks for t in play}) == 7
    crops = load_split(out, "subtask_local")
    assert len(crops) == 14 * 4 and all(len(c.tasks) == 1 for c in crops)
    # ideal-task1 = play minus the task1 demos (2 of them: 14 over 7 sets)
    ideal = load_split(out, "ideal", "task1")
    assert len(ideal) == 12 and all(set(t.tasks) != set(TARGET_TASKS["task1"]) for t in ideal)
    targets = load_split(out, "targets", "task3")
    assert len(targets) == 2 and all(t.tasks == TARGET_TASKS["task3"] for t in targets)
    assert not {t.meta["seed"] for t in play} & {t.meta["seed"] for t in targets}


def test_cache_and_minari_agree(generated, monkeypatch):
    out, _ = generated
    import minari

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(out))
    ds = minari.load_dataset("lit-switch/targets-task2-v0")
    assert ds.total_episodes == 2
    ep = next(ds.iterate_episodes())
    cached = load_split(out, "targets-task2")[0]
    np.testing.assert_array_equal(ep.observations["observation"], cached.observations)
    np.testing.assert_array_equal(ep.infos["completions"], cached.completions)
    assert "lit-switch/play-v0" in minari.list_local_datasets()


def test_same_seed_same_arrays_any_worker_count(generated, tmp_path):
    out, _ = generated
    again, _ = gen.generate_dataset(tmp_path / "again", SPEC, workers=2, preset="t", recorder=fake_record)
    for split in ("play", "targets-task5"):
        a, b = load_split(out, split), load_split(again, split)
        assert [t.meta["seed"] for t in a] == [t.meta["seed"] for t in b]
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x.observations, y.observations)
            np.testing.assert_array_equal(x.actions, y.actions)
    assert read_manifest(out)["fingerprint"] == read_manifest(again)["fingerprint"]


def test_rerun_is_a_no_op_and_other_dataset_refused(generated):
    out, _ = generated
    before = (out / "manifest.json").stat().st_mtime_ns
    assert gen.generate_dataset(out, SPEC, workers=1, recorder=fake_record) == (out, False)
    assert (out / "manifest.json").stat().st_mtime_ns == before
    other = {**SPEC, "seed": 4}
    with pytest.raises(UserError, match="holds a different dataset"):
        gen.generate_dataset(out, other, workers=1, recorder=fake_record)
    # same config, another expert version: kept, with a note
    assert gen.generate_dataset(out, {**SPEC, "expert": "v2"}, workers=1) == (out, False)
    assert (out / "manifest.json").stat().st_mtime_ns == before


def test_interrupted_run_leaves_nothing_complete(tmp_path):
    calls = {"n": 0}

    def dying(tasks, seed, **kw):
        calls["n"] += 1
        if calls["n"] > 5:
            raise KeyboardInterrupt
        return fake_record(tasks, seed, **kw)

    with pytest.raises(KeyboardInterrupt):
        gen.generate_dataset(tmp_path / "out", SPEC, workers=1, recorder=dying)
    assert list(tmp_path.iterdir()) == []


def test_a_failing_sequence_is_a_user_error(tmp_path):
    def never(tasks, seed, **kw):
        return SimpleNamespace(**{**vars(fake_record(tasks, seed, **kw)), "success": False})

    spec = gen.dataset_spec(seed=0, play_demos=5, sets=5, max_steps=320, target_demos=1)
    with pytest.raises(UserError, match="expert completed only 0 of 1"):
        gen.generate_dataset(tmp_path / "out", spec, workers=1, recorder=never)
    assert not (tmp_path / "out").exists()


def test_manifest_counts_match(generated):
    out, _ = generated
    man = json.loads((out / "manifest.json").read_text())
    assert man["splits"]["play"]["episodes"] == 14
    assert man["splits"]["play"]["steps"] == sum(len(t) for t in load_split(out, "play"))


def test_failure_while_writing_leaves_no_folder(tmp_path, monkeypatch):
    real = gen.write_minari
    calls = {"n": 0}

    def failing(*a, **kw):
        calls["n"] += 1
        if calls["n"] == 3:
            raise OSError("disk full")
        return real(*a, **kw)

    monkeypatch.setattr(gen, "write_minari", failing)
    with pytest.raises(OSError, match="disk full"):
        gen.generate_dataset(tmp_path / "out", SPEC, workers=1, recorder=fake_record)
    assert list(tmp_path.iterdir()) == []


def test_minari_files_alone_give_the_cached_arrays(generated, tmp_path):
    import shutil

    out, _ = generated
    copy = tmp_path / "nocache"
    shutil.copytree(out, copy)
    shutil.rmtree(copy / "cache")
    for split in ("play", "subtask_local", "ideal-task2", "targets-task4"):
        a, b = load_split(out, split), load_split(copy, split)
        assert len(a) == len(b) > 0
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x.observations, y.observations)
            np.testing.assert_array_equal(x.completions, y.completions)
            assert x.tasks == y.tasks and x.meta["seed"] == y.meta["seed"]
    assert load_split(copy, "subtask_local")[5].meta["offset"] == load_split(out, "subtask_local")[5].meta["offset"]


def test_reset_std_reaches_the_recorder_and_the_fingerprint(tmp_path):
    seen = []

    def rec(tasks, seed, **kw):
        seen.append(kw["arm_std"])
        return fake_record(tasks, seed, **kw)

    spec = gen.dataset_spec(seed=0, play_demos=5, sets=5, max_steps=320, target_demos=1, arm_std=0.07)
    assert spec["reset"] == {"arm_std": 0.07}
    assert gen.config_fingerprint(spec) != gen.config_fingerprint({**spec, "reset": {"arm_std": 0.1}})
    out, made = gen.generate_dataset(tmp_path / "d", spec, workers=1, recorder=rec)
    assert made and set(seen) == {0.07}
    with pytest.raises(UserError, match=r"kitchen.reset.arm_std=0.07.*delete the folder"):
        gen.generate_dataset(out, {**spec, "reset": {"arm_std": 0.1}}, workers=1, recorder=rec)
    # a folder made before the perturbed reset existed (no "reset" in its spec): refused, with the fix
    man = json.loads((out / "manifest.json").read_text())
    man["spec"].pop("reset")
    man["config_fingerprint"] = gen.config_fingerprint(man["spec"])
    (out / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(UserError, match="before the perturbed reset.*delete the folder"):
        gen.generate_dataset(out, spec, workers=1, recorder=rec)
