"""Where an episode starts: the perturbed reset, or a recorded state of a demo plus arm noise.

Two kinds of start, both a function of the episode seed alone:

- ``None`` (the default): ``kitchen.reset.perturbed_reset``, the nominal reset with
  N(0, arm_std^2) on the 7 arm joints (play, targets, today's evaluation);
- a ``Start``: a state of a recorded demo (its MuJoCo state where the recording kept one,
  else the state rebuilt from its 59-d observation), then N(0, arm_std^2) on the arm joints,
  drawn from the same seeded generator as the reset's noise. The evaluation's demo-centred
  mode starts from the demo's first state, the closed-loop probe from a state shortly before
  each subtask.

``SIM_STATE_SPEC`` is what ``sim_state`` records and ``restore`` sets: time, qpos, qvel,
actuator controls and the solver's warm start, so a restored state steps exactly as the
recorded one did (the env's observation noise aside, which comes from its own seeded stream).
Subtasks already complete in the start state are taken off the env's list, so only what the
episode does counts.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from lit_switch.kitchen.reset import N_ARM, arm_limits, perturbation, perturbed_reset
from lit_switch.kitchen.tasks import SUBTASKS, completions_from_object_qpos

SIM_STATE_SPEC = int(mujoco.mjtState.mjSTATE_FULLPHYSICS | mujoco.mjtState.mjSTATE_CTRL
                     | mujoco.mjtState.mjSTATE_WARMSTART)
QPOS, QVEL = 30, 29  # FrankaKitchen-v1: 9 robot + 21 object qpos, 9 + 20 qvel


@dataclass(frozen=True)
class Start:
    """A recorded state to start from: ``sim`` (MuJoCo state, SIM_STATE_SPEC) or ``obs`` (59,)."""

    obs: np.ndarray
    sim: np.ndarray | None = None
    has_velocities: bool = True


def sim_state_size(env) -> int:
    return int(mujoco.mj_stateSize(env.unwrapped.model, SIM_STATE_SPEC))


def sim_state(env) -> np.ndarray:
    """The env's MuJoCo state (SIM_STATE_SPEC), float64 (k,)."""
    base = env.unwrapped
    out = np.empty(sim_state_size(env))
    mujoco.mj_getState(base.model, base.data, out, SIM_STATE_SPEC)
    return out


def _set_from_obs(data, obs: np.ndarray, has_velocities: bool) -> None:
    """qpos/qvel from a 59-d observation (robot qpos 0:9, qvel 9:18, objects 18:39, 39:59)."""
    data.qpos[:9] = obs[0:9]
    data.qpos[9:QPOS] = obs[18:39]
    data.qvel[:] = 0.0
    if has_velocities:
        data.qvel[:9] = obs[9:18]
        data.qvel[9:QVEL] = obs[39:59]
    data.ctrl[:9] = obs[0:9]  # position servos: hold where the robot is


def restore(env, seed: int, start: Start | None, arm_std: float):
    """Start an episode of ``env``: (obs, info) like ``env.reset``; see the module docstring."""
    if start is None:
        return perturbed_reset(env, int(seed), float(arm_std))
    env.reset(seed=int(seed))  # the env's noise stream and task lists, as after any reset
    kitchen = env.unwrapped
    robot = kitchen.robot_env
    model, data = robot.model, robot.data
    if start.sim is not None:
        if len(start.sim) != sim_state_size(env):
            raise ValueError(f"recorded simulator state has {len(start.sim)} values, this env's has {sim_state_size(env)}")
        mujoco.mj_setState(model, data, np.asarray(start.sim, dtype=np.float64), SIM_STATE_SPEC)
    else:
        _set_from_obs(data, np.asarray(start.obs, dtype=np.float64), start.has_velocities)
    noise = perturbation(int(seed), float(arm_std))
    if noise.any():
        lo, hi = arm_limits(env)
        q = data.qpos[:N_ARM].copy()
        q_new = np.clip(q + noise, np.minimum(lo, q), np.maximum(hi, q))
        data.ctrl[:N_ARM] += q_new - q
        data.qpos[:N_ARM] = q_new
    mujoco.mj_forward(model, data)
    obs = kitchen._get_obs(robot._get_obs())  # also sets the base of the next position targets
    done = completions_from_object_qpos(data.qpos[9:QPOS][None])[0]
    already = [t for j, t in enumerate(SUBTASKS) if done[j] and t in kitchen.tasks_to_complete]
    for t in already:
        kitchen.tasks_to_complete.discard(t)
        kitchen.episode_task_completions.append(t)
    info = {"tasks_to_complete": list(kitchen.tasks_to_complete),
            "episode_task_completions": list(kitchen.episode_task_completions), "step_task_completions": []}
    return obs, info
