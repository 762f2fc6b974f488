"""Episode starts from a recorded demo state (kitchen/starts.py) and what a recording keeps."""

from __future__ import annotations

import numpy as np
import pytest

from lit_switch.data.generation import record_to_trajectory
from lit_switch.evaluation.envs import KitchenEnvs
from lit_switch.evaluation.probe import demo_start
from lit_switch.kitchen.expert import record_episode
from lit_switch.kitchen.expert.style import Style
from lit_switch.kitchen.starts import Start, restore
from lit_switch.kitchen.tasks import SUBTASKS

TASKS = ("microwave", "light switch")


@pytest.fixture(scope="module")
def demo():
    rec = record_episode(TASKS, 7, max_steps=120, arm_std=0.1)
    assert rec.success
    return rec, record_to_trajectory(rec, "targets")


def test_a_target_demo_keeps_its_states_and_phases_a_play_demo_only_its_phases(demo):
    rec, tr = demo
    assert tr.sim_state is not None and len(tr.sim_state) == len(tr) + 1
    assert record_to_trajectory(rec, "play").sim_state is None
    ph = tr.meta["phases"]
    assert set(ph) == set(TASKS)
    for t in TASKS:  # plan <= approach, contact < reward < end (a push plan closes before its approach)
        p = ph[t]
        assert p["plan"] <= min(p["approach"], p["contact"]), (t, p)
        assert max(p["approach"], p["contact"]) < rec.reward_steps[t] < p["end"], (t, p)


def test_restoring_a_state_steps_like_the_recording(demo):
    """From the recorded state at t the executed action leads to observation t + 1 (up to the
    env's +-1e-3 observation noise); a subtask already done there is not counted again."""
    rec, tr = demo
    t_mw = rec.reward_steps["microwave"]
    with KitchenEnvs(TASKS, 2, workers=1, arm_std=0.0, max_steps=50) as envs:
        for t in (3, t_mw + 5):
            obs = envs.reset([11, 12], [demo_start(tr, t), Start(obs=tr.observations[t])])
            assert np.abs(obs[:, :9] - tr.observations[t, :9]).max() < 3e-3
            nxt, done = envs.step(np.stack([rec.executed[t]] * 2))
            pos = np.r_[0:9, 18:39]  # positions (velocities carry larger observation noise)
            assert np.abs(nxt[0, pos] - tr.observations[t + 1, pos]).max() < 5e-3  # exact state: within the noise
            assert np.abs(nxt[1, 18:39] - tr.observations[t + 1, 18:39]).max() < 5e-3  # rebuilt from obs
            assert done == [[], []]
    # the microwave, open at t_mw + 5, is off the env's list
    from lit_switch.kitchen.env import make_env

    env = make_env(TASKS, max_episode_steps=10)
    _, info = restore(env, 3, demo_start(tr, t_mw + 5), 0.0)
    assert info["tasks_to_complete"] == ["light switch"] and info["episode_task_completions"] == ["microwave"]
    env.close()


def test_arm_noise_of_a_restored_start_is_the_seeds(demo):
    _, tr = demo
    with KitchenEnvs(TASKS, 3, workers=1, arm_std=0.05, max_steps=5) as envs:
        a = envs.reset([1, 2, 1], [demo_start(tr, 10)] * 3)
    assert np.abs(a[0, :7] - a[2, :7]).max() < 3e-3          # same seed, same pose (noise aside)
    assert np.abs(a[0, :7] - a[1, :7]).max() > 0.02          # another seed, another pose
    assert np.abs(a[0, 7:9] - tr.observations[10, 7:9]).max() < 3e-3  # fingers untouched


def test_intended_labels_are_the_action_before_its_noise():
    r = record_episode(("light switch",), 3, max_steps=50, style=Style(noise=0.1, labels="intended"))
    d = np.abs(r.actions - r.executed)
    assert d[:, 7:].max() == 0.0 and d[:, :7].mean() > 0.02  # arm entries differ by the noise, fingers not
    again = record_episode(("light switch",), 3, max_steps=50, style=Style(noise=0.1, labels="executed"))
    np.testing.assert_array_equal(again.actions, r.executed)  # the same run, the other label


def test_visible_grasp_closes_while_moving_in_and_timer_after_a_standstill():
    def close_step(rec):
        ph = rec.info["phases"]["microwave"]
        g = rec.executed[:, 7]
        return ph, int(np.flatnonzero(g[ph["approach"]:] < 0)[0]) + ph["approach"]

    vis = record_episode(("microwave",), 2, max_steps=60, arm_std=0.0, style=Style(grasp="visible"))
    tim = record_episode(("microwave",), 2, max_steps=60, arm_std=0.0, style=Style(grasp="timer"))
    assert vis.success and tim.success
    log = {r: s for task, entry, _ in vis.info["log"] if isinstance(entry, list) for r, s, *_ in entry}
    ph, c = close_step(vis)
    grip = [e for task, entry, _ in vis.info["log"] if isinstance(entry, list) for e in entry if e[0] == "grip"][0]
    assert c < grip[2] and "approach" in log                 # closed inside the approach segment
    assert ph["contact"] == c
    ph_t, c_t = close_step(tim)
    grip_t = [e for task, entry, _ in tim.info["log"] if isinstance(entry, list) for e in entry if e[0] == "grip"][0]
    assert c_t == grip_t[2] and grip_t[3] - grip_t[2] == 2    # the timer expert closes in a 2-step grip
    assert SUBTASKS.index("microwave") == 0
