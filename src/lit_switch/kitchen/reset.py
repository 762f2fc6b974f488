"""The seeded, perturbed reset every episode starts from (play, target demos, evaluation).

FrankaKitchen-v1's own reset is deterministic: a fixed ``init_qpos``, the seed only changes
the +-0.001 observation noise (shared notes, kitchen-env.md). Replaying a demo's actions
open-loop from such a reset repeats the demo, so a learned agent would be pointless. Here the
7 arm joints of the reset get Gaussian noise N(0, arm_std^2) (rad), drawn from
``np.random.default_rng([seed, RESET_TAG])``: a function of the episode seed alone, so the
disjoint seed streams of play, targets and evaluation (``data.generation.episode_seed``) give
separate perturbations. The noisy pose is clipped to the joint limits the env enforces (model
range and ``franka_config.xml`` bounds, ``LIMIT_MARGIN`` inside them, but never tighter than
the default pose itself: joint 2 starts at -1.7685, beyond the model's -1.7628). Objects,
fingers and velocities are untouched.

One call per env: ``perturbed_reset(env, seed, arm_std)`` instead of ``env.reset(seed=seed)``.
A vector env (``gymnasium.vector.SyncVectorEnv``) is reset per sub-env,
``[perturbed_reset(e, s, arm_std) for e, s in zip(vec.envs, seeds)]``, and its own autoreset
must not be relied on (it would call the plain reset); ``AsyncVectorEnv`` would need the call
inside the worker (e.g. a wrapper whose ``reset`` calls ``perturbed_reset(self.env, ...)``).
"""

from __future__ import annotations

import numpy as np

DEFAULT_ARM_STD = 0.1  # rad; configs/kitchen.yaml kitchen.reset.arm_std (tested equal)
RESET_TAG = 0x5E7  # second word of the reset generator's seed: [seed, RESET_TAG]
LIMIT_MARGIN = 0.02  # rad kept inside the effective joint limits
N_ARM = 7


def perturbation(seed: int, arm_std: float) -> np.ndarray:
    """The raw (7,) arm-joint noise of episode ``seed`` (before clipping to the limits).

    Pure: ``arm_std * standard_normal(7)`` from ``default_rng([seed, RESET_TAG])``, so the noise
    of one seed at two stds differs only by the factor. ``seed`` must be >= 0.
    """
    if arm_std < 0:
        raise ValueError(f"arm_std={arm_std}: must be >= 0")
    if arm_std == 0:
        return np.zeros(N_ARM)
    rng = np.random.default_rng([int(seed), RESET_TAG])
    return float(arm_std) * rng.standard_normal(N_ARM)


def arm_limits(env) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) (7,) the perturbed arm pose is clipped to.

    The intersection of the model's joint range and the env's ``robot_pos_bound`` (the bounds
    it clips position targets to), ``LIMIT_MARGIN`` inside, widened to contain the default pose.
    """
    robot = env.unwrapped.robot_env
    rng_model = robot.model.jnt_range[:N_ARM]
    bound = robot.robot_pos_bound[:N_ARM]
    q0 = np.asarray(robot.init_qpos[:N_ARM], dtype=float)
    lo = np.maximum(rng_model[:, 0], bound[:, 0]) + LIMIT_MARGIN
    hi = np.minimum(rng_model[:, 1], bound[:, 1]) - LIMIT_MARGIN
    return np.minimum(lo, q0), np.maximum(hi, q0)


def perturbed_pose(env, seed: int, arm_std: float) -> np.ndarray:
    """The (7,) arm qpos episode ``seed`` starts from: default + perturbation, clipped."""
    q0 = np.asarray(env.unwrapped.robot_env.init_qpos[:N_ARM], dtype=float)
    lo, hi = arm_limits(env)
    return np.clip(q0 + perturbation(seed, arm_std), lo, hi)


def perturbed_reset(env, seed: int, arm_std: float):
    """``env.reset(seed=seed)``, then the arm moved to ``perturbed_pose``; returns (obs, info).

    ``arm_std == 0`` returns exactly ``env.reset(seed=seed)``. Otherwise the noise-free state
    gets the new arm qpos (qvel zero) and ``mj_forward``; the observation keeps the reset's
    observation noise, shifted by the same joint offsets (so the env's ``np_random`` stream,
    and with it every later observation noise, is the same as after a plain reset), and the
    env's ``_last_robot_qpos`` (the base of its next position targets) and the arm actuators'
    ``ctrl`` are moved with it, so the first action acts from the perturbed pose.
    """
    import mujoco

    obs, info = env.reset(seed=int(seed))
    if arm_std == 0:
        return obs, info
    robot = env.unwrapped.robot_env
    model, data = robot.model, robot.data
    q_new = perturbed_pose(env, seed, arm_std)
    delta = q_new - data.qpos[:N_ARM]
    data.qpos[:N_ARM] = q_new
    data.qvel[:N_ARM] = 0.0
    data.ctrl[:N_ARM] = q_new
    mujoco.mj_forward(model, data)
    robot._last_robot_qpos = robot._last_robot_qpos.copy()
    robot._last_robot_qpos[:N_ARM] += delta
    observation = obs["observation"].copy()
    observation[:N_ARM] += delta
    obs = {**obs, "observation": observation}
    return obs, info
