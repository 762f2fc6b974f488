"""Readers: small files in exactly the D4RL and Minari kitchen layouts, written here, read back."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from lit_switch.data.crop import crop_bounds, play_end, subtask_local
from lit_switch.data.d4rl_io import demo_bounds, read_d4rl
from lit_switch.data.minari_io import first_completions
from lit_switch.data.stats import crop_stats, split_stats
from lit_switch.data.store import available_splits, load_split
from lit_switch.data.trajectory import Trajectory
from lit_switch.kitchen.tasks import OBS_ELEMENT_GOALS, SUBTASKS

MW, KETTLE, SLIDE = 22 - 9, slice(23 - 9, 30 - 9), 19 - 9   # object-qpos columns (0..20)


def object_rows() -> list[np.ndarray]:
    """Two demos' (n, 21) object qpos: demo 0 (50 rows) opens the microwave linearly
    (within 0.3 of -0.75 from row 30: x_30 = -0.459) and has the kettle at goal from row 40;
    demo 1 (30 rows) has the slide cabinet at goal from row 10."""
    a = np.zeros((50, 21), np.float32)
    a[:, MW] = -0.75 * np.arange(50) / 49
    a[40:, KETTLE] = OBS_ELEMENT_GOALS["kettle"]
    b = np.zeros((30, 21), np.float32)
    b[10:, SLIDE] = 0.37
    return [a, b]


def write_d4rl(path, width: int = 60, keys=("observations", "actions", "rewards", "terminals", "timeouts", "infos")):
    objs = object_rows()
    n = sum(len(o) for o in objs)
    rng = np.random.default_rng(0)
    obs = np.zeros((n, width), np.float32)
    obs[:, 0:9] = rng.normal(size=(n, 9))
    obs[:, 9:30] = np.concatenate(objs)[:, : min(21, width - 9)] if width >= 30 else 0
    if width == 60:
        obs[:, 30:60] = 0.5  # the constant goal block
    term = np.zeros(n, np.float32)
    term[[49, 79]] = 1
    arrays = {"observations": obs, "actions": rng.uniform(-1, 1, (n, 9)).astype(np.float32),
              "rewards": np.zeros(n, np.float32), "terminals": term, "timeouts": np.zeros(n, bool),
              "infos": np.zeros(n, np.int64)}
    with h5py.File(path, "w") as f:
        for k in keys:
            f[k] = arrays[k]
    return arrays


def test_demo_bounds():
    assert demo_bounds(np.array([0, 0, 1, 0, 1, 0])) == [(0, 3), (3, 5), (5, 6)]
    assert demo_bounds(np.array([0, 1])) == [(0, 2)]


def test_first_completions_marks_the_step_before_the_first_hit():
    within = np.zeros((6, 7), bool)
    within[3:, 0] = True          # first observation within: 3 -> reward at step 2
    within[:, 1] = True           # within from the start: not completed in this episode
    c = first_completions(within)
    assert c.shape == (5, 7) and np.flatnonzero(c[:, 0]).tolist() == [2] and not c[:, 1].any()


def test_read_d4rl_maps_layout_and_recovers_reward_steps(tmp_path):
    arrays = write_d4rl(tmp_path / "kitchen-mixed-v0.hdf5")
    demos = read_d4rl(tmp_path / "kitchen-mixed-v0.hdf5")
    assert [len(d) for d in demos] == [49, 29]          # n rows -> n - 1 actions
    d = demos[0]
    assert d.observations.shape == (50, 59) and not d.has_velocities
    np.testing.assert_array_equal(d.observations[:, 0:9], arrays["observations"][:50, 0:9])
    np.testing.assert_array_equal(d.observations[:, 18:39], arrays["observations"][:50, 9:30])
    assert not d.observations[:, 9:18].any() and not d.observations[:, 39:].any()
    np.testing.assert_array_equal(d.actions, arrays["actions"][:49])
    assert d.tasks == ("microwave", "kettle")
    assert d.reward_steps() == {"microwave": 29, "kettle": 39}
    assert d.rewards.sum() == 2 and d.rewards[29] == 1
    assert demos[1].tasks == ("slide cabinet",) and demos[1].reward_steps() == {"slide cabinet": 9}


def test_crops_of_d4rl_file(tmp_path):
    write_d4rl(tmp_path / "k.hdf5")
    assert available_splits(tmp_path / "k.hdf5") == ["play", "subtask_local"]
    crops = load_split(tmp_path / "k.hdf5", "subtask_local")
    # microwave t_r=29 (-25, 14): steps 4..43; kettle t_r=39 (-15, 34): 24..73 clipped to 49;
    # slide t_r=9 (-15, 24): 0..33 clipped to 29
    assert [(c.tasks[0], c.meta["offset"], len(c)) for c in crops] == [
        ("microwave", 4, 40), ("kettle", 24, 25), ("slide cabinet", 0, 29)]
    assert crops[0].reward_steps()["microwave"] == 25
    s = crop_stats(load_split(tmp_path / "k.hdf5", "play"), crops)
    assert s["kept_steps"] == 94 and s["play_steps"] == 78
    # covered: demo 0 steps 4..48 (45 of 49), demo 1 all 29 -> 4 of 78 uncovered
    assert s["uncovered_share"] == round(4 / 78, 4)


def test_crop_bounds_and_play_end():
    assert crop_bounds(30, "microwave", 100) == (5, 45)
    assert crop_bounds(20, "microwave", 30) == (0, 30)
    c = np.zeros((100, 7), bool)
    c[20, SUBTASKS.index("kettle")] = True
    c[60, SUBTASKS.index("hinge cabinet")] = True
    tr = Trajectory(np.zeros((101, 59), np.float32), np.zeros((100, 9), np.float32), np.zeros(100, np.float32),
                    c, None, ("kettle", "hinge cabinet"))
    assert play_end(tr) == 60 + 9 + 1
    assert [len(x) for x in subtask_local([tr])] == [50, 40]


def write_minari_kitchen(root, monkeypatch, dataset="D4RL/kitchen/mixed-v2"):
    """A Minari dataset in the released kitchen layout (dict observations, 4 goal keys)."""
    import gymnasium as gym
    import minari
    from minari.data_collector import EpisodeBuffer

    monkeypatch.setenv("MINARI_DATASETS_PATH", str(root))
    box = lambda k: gym.spaces.Box(-np.inf, np.inf, (k,), np.float64)  # noqa: E731
    goal_tasks = ("microwave", "kettle", "light switch", "slide cabinet")
    space = gym.spaces.Dict({"observation": box(59),
                             "achieved_goal": gym.spaces.Dict({t: box(len(OBS_ELEMENT_GOALS[t])) for t in goal_tasks}),
                             "desired_goal": gym.spaces.Dict({t: box(len(OBS_ELEMENT_GOALS[t])) for t in goal_tasks})})
    rng = np.random.default_rng(1)
    buffers = []
    for i, obj in enumerate(object_rows()):
        n = len(obj)
        obs = rng.normal(size=(n, 59))
        obs[:, 18:39] = obj
        goals = {t: np.tile(OBS_ELEMENT_GOALS[t], (n, 1)) for t in goal_tasks}
        buffers.append(EpisodeBuffer(
            id=i, observations={"observation": obs, "achieved_goal": goals, "desired_goal": goals},
            actions=rng.uniform(-1, 1, (n - 1, 9)), rewards=np.zeros(n - 1),
            terminations=np.zeros(n - 1, bool), truncations=np.eye(n - 1, dtype=bool)[-1],
            infos={"ctrl": rng.normal(size=(n, 9))}))
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        minari.create_dataset_from_buffers(dataset_id=dataset, buffer=buffers, env=None, observation_space=space,
                                           action_space=gym.spaces.Box(-1, 1, (9,), np.float32))
    return root / dataset


def test_minari_kitchen_by_id_and_by_folder(tmp_path, monkeypatch):
    folder = write_minari_kitchen(tmp_path, monkeypatch)
    by_id = load_split("D4RL/kitchen/mixed-v2", "play")
    by_dir = load_split(folder, "play")
    by_file = load_split(folder / "data" / "main_data.hdf5", "play")
    for demos in (by_id, by_dir, by_file):
        assert [len(d) for d in demos] == [49, 29]
        assert demos[0].tasks == ("microwave", "kettle") and demos[0].has_velocities
        assert demos[0].reward_steps() == {"microwave": 29, "kettle": 39}
    assert len(load_split("D4RL/kitchen/mixed-v2", "subtask_local")) == 3
    st = split_stats(by_id)
    assert st == {"trajectories": 2, "steps": 78, "mean_length": 39.0,
                  "subtask_counts": {"microwave": 1, "kettle": 1, "slide cabinet": 1},
                  "distinct_sets": 2, "sets": {"microwave,kettle": 1, "slide cabinet": 1}}


def test_generated_split_needs_a_task(tmp_path):
    from lit_switch.errors import UserError

    write_d4rl(tmp_path / "k.hdf5")
    with pytest.raises(UserError, match="only the splits play, subtask_local"):
        load_split(tmp_path / "k.hdf5", "ideal", "task1")
    with pytest.raises(UserError, match="needs a target task"):
        load_split(tmp_path / "k.hdf5", "targets")
