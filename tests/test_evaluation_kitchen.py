"""Rollouts in the real FrankaKitchen-v1: env processes give the same episodes as stepping in
this process, and the open-loop replay baseline replays an expert demo exactly from the
unperturbed reset (that it fails from perturbed ones is measured by scripts/reset_noise_sweep.py)."""

from __future__ import annotations

import numpy as np

from lit_switch.agents.flat import ReplayAgent
from lit_switch.data.generation import record_to_trajectory
from lit_switch.evaluation.callback import eval_seeds
from lit_switch.evaluation.envs import KitchenEnvs
from lit_switch.evaluation.rollout import run_episodes
from lit_switch.kitchen.expert import record_episode

TASKS = ("microwave", "light switch")


def test_env_processes_match_stepping_in_process():
    seeds = eval_seeds(0, 3)
    actions = np.random.default_rng(0).uniform(-1, 1, (4, 3, 9))
    out = []
    for workers in (1, 2):
        with KitchenEnvs(TASKS, 3, workers=workers, arm_std=0.1) as envs:
            assert envs.workers == workers
            obs = [envs.reset(seeds)]
            for a in actions:
                obs.append(envs.step(a, np.array([True, False, True]))[0])
            out.append(np.stack(obs))
    np.testing.assert_allclose(out[0], out[1])
    assert not np.allclose(out[0][0, 0, :7], out[0][0, 1, :7])       # seeded, different starts
    np.testing.assert_array_equal(out[0][1:, 1], np.repeat(out[0][:1, 1], 4, axis=0))  # inactive env not stepped


def test_replay_repeats_the_demo_from_its_own_reset_only():
    rec = record_episode(TASKS, 7, max_steps=200, arm_std=0.0)
    assert rec.success
    demo = record_to_trajectory(rec, "targets")
    with KitchenEnvs(TASKS, 1, workers=1, arm_std=0.0) as envs:
        ep = run_episodes(ReplayAgent(), demo, envs, [7], max_steps=200)[0]
    assert ep.success and ep.ordered and ep.completed == sorted(rec.reward_steps.items(), key=lambda kv: kv[1])
    assert ep.length == 1 + max(rec.reward_steps.values()) and ep.skill_steps == 0
    assert ep.to_dict()["trace"]["policy"] == ["replay"] * ep.length
