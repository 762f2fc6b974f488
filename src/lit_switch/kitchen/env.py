"""FrankaKitchen-v1 factory: the one place the env is built."""

from __future__ import annotations

import ctypes.util
import os
import warnings

# Nothing here renders. MUJOCO_GL=osmesa makes `import mujoco` fail outright where libOSMesa is
# missing (a fresh machine), so only pick it, for later rendering, where the library exists.
if "MUJOCO_GL" not in os.environ and ctypes.util.find_library("OSMesa"):
    os.environ["MUJOCO_GL"] = "osmesa"

# Layout of the 59-d FrankaKitchen-v1 observation (see shared notes, kitchen-env.md).
ROBOT_QPOS = slice(0, 9)
ROBOT_QVEL = slice(9, 18)
OBJECT_QPOS = slice(18, 39)
OBJECT_QVEL = slice(39, 59)
OBS_DIM = 59
ACTION_DIM = 9
EPISODE_STEPS = 280  # the registered TimeLimit; the evaluation horizon


def make_env(tasks, *, max_episode_steps: int = 320, terminate: bool = False, **kwargs):
    """A FrankaKitchen-v1 env for ``tasks``, recording past the last reward by default."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        import gymnasium as gym

        from lit_switch.terminal import silence_notices

        silence_notices()
        import gymnasium_robotics

        gym.register_envs(gymnasium_robotics)
        return gym.make(
            "FrankaKitchen-v1",
            tasks_to_complete=list(tasks),
            max_episode_steps=max_episode_steps,
            terminate_on_tasks_completed=terminate,
            **kwargs,
        )
