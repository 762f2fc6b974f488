"""How many env steps building a kitchen env costs (docs/expert.md): the second build after the
imports, against the mean of 200 zero-action steps.

    .venv/bin/python docs/notes/scripts/env_build_cost.py
"""

import time

import numpy as np

from lit_switch.kitchen.env import make_env

TASKS = ["microwave", "kettle", "bottom burner", "light switch"]

make_env(TASKS, max_episode_steps=280, terminate=False).close()  # imports and the first compile
t = time.perf_counter()
env = make_env(TASKS, max_episode_steps=280, terminate=False)
build = time.perf_counter() - t
env.reset(seed=0)
action = np.zeros(env.action_space.shape)
t = time.perf_counter()
for _ in range(200):
    env.step(action)
step = (time.perf_counter() - t) / 200
print(f"build {build * 1000:.0f} ms, step {step * 1000:.2f} ms: a build costs about {build / step:.0f} steps")
