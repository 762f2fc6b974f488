"""The episode start as a Gymnasium wrapper (kitchen/episode_start.py): Gymnasium's own vector
envs start episodes exactly as our env pool does, per env from one shared ``options`` dict."""

from __future__ import annotations

import numpy as np
import pytest

from lit_switch.evaluation.envs import KitchenEnvs
from lit_switch.kitchen.env import make_env
from lit_switch.kitchen.episode_start import EpisodeStart, make_started_env, vector_env
from lit_switch.kitchen.reset import perturbed_reset
from lit_switch.kitchen.starts import Start

TASKS = ("microwave", "light switch")


@pytest.fixture(scope="module")
def recorded() -> Start:
    """A state 15 random steps into an episode, as a start rebuilt from its observation."""
    env = make_env(TASKS, max_episode_steps=20)
    obs, _ = env.reset(seed=5)
    rng = np.random.default_rng(5)
    for _ in range(15):
        obs, *_ = env.step(rng.uniform(-1, 1, 9))
    env.close()
    return Start(obs=np.asarray(obs["observation"]))


def test_the_wrapper_resets_as_the_perturbed_reset_and_from_a_start(recorded):
    env, plain = make_started_env(TASKS, 0.1, 10), make_env(TASKS, max_episode_steps=11)
    got, _ = env.reset(seed=3)
    want, _ = perturbed_reset(plain, 3, 0.1)
    np.testing.assert_array_equal(got["observation"], want["observation"])
    a, _ = env.reset(seed=3, options={"start": recorded})
    assert np.abs(a["observation"][:7] - recorded.obs[:7]).max() > 0.02          # the seed's arm noise
    np.testing.assert_allclose(a["observation"][18:39], recorded.obs[18:39], atol=3e-3)  # objects kept
    with pytest.raises(ValueError, match="needs seed="):
        env.reset()
    with pytest.raises(ValueError, match="has 1 entries: none for env 2"):
        EpisodeStart(plain, 0.1, index=2).reset(seed=1, options={"starts": [None]})
    with pytest.raises(ValueError, match="arm_std=-1"):
        EpisodeStart(plain, -1)
    env.close()
    plain.close()


def test_async_vector_env_starts_and_steps_as_our_pool(recorded):
    """One options dict for all sub-envs: each picks its own start by index."""
    seeds, starts = [21, 22, 23], [None, recorded, recorded]
    actions = np.random.default_rng(0).uniform(-1, 1, (3, 3, 9))
    vec = vector_env(TASKS, 3, 0.1, 10, asynchronous=True)
    try:
        obs, _ = vec.reset(seed=seeds, options={"starts": starts})
        theirs = [obs["observation"]] + [vec.step(a)[0]["observation"] for a in actions]
    finally:
        vec.close()
    with KitchenEnvs(TASKS, 3, workers=1, arm_std=0.1, max_steps=10) as envs:
        ours = [envs.reset(seeds, starts)] + [envs.step(a)[0] for a in actions]
    np.testing.assert_array_equal(np.stack(theirs), np.stack(ours))
    assert np.abs(ours[0][0, 9:16]).max() < 1e-2 < np.abs(recorded.obs[9:16]).max()  # env 0 at rest: the reset
    np.testing.assert_allclose(ours[0][1, 9:16], recorded.obs[9:16], atol=1e-2)    # env 1 moving: the start
    assert np.abs(ours[0][1, :7] - ours[0][2, :7]).max() > 0.02                   # other seed, other arm noise
