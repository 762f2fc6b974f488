"""The perturbed reset (kitchen/reset.py): exactness at 0, seeding, the state it leaves, the config."""

from __future__ import annotations

import numpy as np
import pytest

from lit_switch.kitchen.env import make_env
from lit_switch.kitchen.reset import (
    DEFAULT_ARM_STD,
    arm_limits,
    perturbation,
    perturbed_pose,
    perturbed_reset,
)

OBS_NOISE = 0.001  # robot_noise_ratio 0.01 x pos_noise_amp 0.1 (uniform)


@pytest.fixture(scope="module")
def env():
    e = make_env(["light switch"], max_episode_steps=40)
    yield e
    e.close()


def test_zero_std_is_the_plain_reset(env) -> None:
    plain, _ = env.reset(seed=11)
    q_plain = env.unwrapped.data.qpos.copy()
    obs, info = perturbed_reset(env, 11, 0.0)
    np.testing.assert_array_equal(obs["observation"], plain["observation"])
    np.testing.assert_array_equal(env.unwrapped.data.qpos, q_plain)
    assert info["step_task_completions"] == []


def test_seeded_same_seed_same_obs_other_seed_other(env) -> None:
    a, _ = perturbed_reset(env, 3, 0.05)
    b, _ = perturbed_reset(env, 3, 0.05)
    c, _ = perturbed_reset(env, 4, 0.05)
    np.testing.assert_array_equal(a["observation"], b["observation"])
    assert np.abs(a["observation"][:7] - c["observation"][:7]).max() > 0.01


def test_perturbation_is_pure_and_has_the_std() -> None:
    np.testing.assert_array_equal(perturbation(5, 0.1), perturbation(5, 0.1))
    np.testing.assert_allclose(perturbation(5, 0.2), 2 * perturbation(5, 0.1))
    assert np.array_equal(perturbation(5, 0.0), np.zeros(7))
    noise = np.stack([perturbation(s, 0.05) for s in range(2000)])
    assert noise.shape == (2000, 7)
    np.testing.assert_allclose(noise.std(axis=0), 0.05, rtol=0.08)
    assert np.abs(noise.mean(axis=0)).max() < 0.005
    # separate seed streams (episode_seed) give separate draws
    assert not np.allclose(perturbation(10_000_000, 0.1), perturbation(11_000_000, 0.1))
    with pytest.raises(ValueError):
        perturbation(0, -0.1)


def test_state_and_observation_match_the_perturbed_pose(env) -> None:
    robot = env.unwrapped.robot_env
    q0 = robot.init_qpos[:7].copy()
    obs, _ = perturbed_reset(env, 7, 0.1)
    pose = perturbed_pose(env, 7, 0.1)
    lo, hi = arm_limits(env)
    np.testing.assert_allclose(pose, np.clip(q0 + perturbation(7, 0.1), lo, hi))
    np.testing.assert_array_equal(robot.data.qpos[:7], pose)
    assert np.all(robot.data.qvel[:9] == 0.0)
    np.testing.assert_array_equal(robot.data.ctrl[:7], pose)
    assert np.abs(obs["observation"][:7] - pose).max() <= OBS_NOISE + 1e-9
    assert np.abs(obs["observation"][9:18]).max() <= OBS_NOISE + 1e-9  # velocities: noise only
    # the env's next position targets start from the perturbed (observed) pose
    np.testing.assert_allclose(robot._last_robot_qpos[:7], obs["observation"][:7])
    # objects and fingers untouched
    np.testing.assert_array_equal(robot.data.qpos[7:], robot.init_qpos[7:])


def test_clipped_to_the_limits_but_not_tighter_than_the_default(env) -> None:
    q0 = env.unwrapped.robot_env.init_qpos[:7]
    lo, hi = arm_limits(env)
    assert np.all(lo <= q0) and np.all(q0 <= hi)
    assert lo[1] == pytest.approx(q0[1])  # joint 2 starts beyond its model limit
    poses = np.stack([perturbed_pose(env, s, 1.0) for s in range(50)])
    assert np.all(poses >= lo) and np.all(poses <= hi)


def test_zero_actions_do_not_snap_back(env) -> None:
    q0 = env.unwrapped.robot_env.init_qpos[:7].copy()
    perturbed_reset(env, 21, 0.2)
    pose = env.unwrapped.data.qpos[:7].copy()
    assert np.linalg.norm(pose - q0) > 0.2
    for _ in range(3):
        env.step(np.zeros(9, dtype=np.float32))
    q = env.unwrapped.data.qpos[:7]
    # only the gravity sag (about 0.07 rad on joint 3 in 3-5 steps), no return to the default
    assert np.abs(q - pose).max() < 0.1
    assert np.linalg.norm(q - pose) < 0.5 * np.linalg.norm(q - q0)


def test_expert_completes_a_subtask_from_a_perturbed_reset() -> None:
    from lit_switch.kitchen.expert import record_episode

    r = record_episode(("light switch",), 0, max_steps=60, arm_std=0.05)
    assert r.success and r.reward_steps["light switch"] < 60
    plain = record_episode(("light switch",), 0, max_steps=60, arm_std=0.0)
    assert np.abs(r.observations[0, :7] - plain.observations[0, :7]).max() > 0.01


def test_config_default_is_the_code_default() -> None:
    from lit_switch.config import load_config

    assert float(load_config().kitchen.reset.arm_std) == DEFAULT_ARM_STD
