"""Rollouts in the real FrankaKitchen-v1: env processes, with the agents inside them, give the
same episodes as stepping in this process, and the open-loop replay baseline replays an expert demo exactly from the
unperturbed reset (that it fails from perturbed ones is measured by docs/notes/scripts/reset_noise_sweep.py)."""

from __future__ import annotations

import numpy as np
import pytest
from test_agents import alphas_for, small_models

from lit_switch.agents.build import build_agent
from lit_switch.agents.flat import ReplayAgent
from lit_switch.config import load_config
from lit_switch.data.generation import record_to_trajectory
from lit_switch.errors import UserError
from lit_switch.evaluation.callback import eval_seeds
from lit_switch.evaluation.envs import KitchenEnvs
from lit_switch.evaluation.probe import demo_start
from lit_switch.evaluation.rollout import run_episodes
from lit_switch.kitchen.expert import record_episode
from lit_switch.stages.resolve import agent_settings

TASKS = ("microwave", "light switch")


def test_env_processes_match_stepping_in_process():
    seeds = eval_seeds(0, 3)
    actions = np.random.default_rng(0).uniform(-1, 1, (4, 3, 9))
    out = []
    for workers in (1, 2):
        with KitchenEnvs(TASKS, 3, workers=workers, arm_std=0.1, block=2) as envs:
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


class FailingAgent(ReplayAgent):
    """Raises a UserError from its first act: the env worker that runs it must hand it back."""

    def _act(self, states):
        raise UserError("the agent refused to act")


@pytest.fixture(scope="module")
def demo():
    rec = record_episode(TASKS, 7, max_steps=120, arm_std=0.1)
    assert rec.success
    return record_to_trajectory(rec, "targets")


def _played(eps, agent) -> dict:
    """What an evaluation keeps of ``run_episodes``: the episodes' dicts (scores apart), the full
    traces (scores unrounded) and the kept states."""
    dicts = [e.to_dict() for e in eps]
    for d in dicts:
        d["trace"].pop("score")
    return {"dicts": dicts, "scores": np.array([tr.score for tr in agent.traces]),
            "traces": [(tr.policy, tr.index, tr.goal) for tr in agent.traces],
            "positions": [e.positions for e in eps]}


def test_agents_in_env_workers_play_the_episodes_of_this_process(demo):
    """Blocks of 2 + 1 envs, played one after another here (workers=1) or one per worker with a
    copy of each agent (workers=2): the same episodes, traces and kept states to the bit, for
    the replay agent and learned agents of small random-weight nets (learned look-up,
    classifier and VAE-scan switching, sampled skills) and the probe's mid-demo starts. The
    nets' float32 outputs depend on the batch size in their last bits, so this holds because
    the block layout does not depend on the process count (evaluation/envs.py)."""
    cfg = load_config(["retrieval.metric=learned", "fist.replan_every=2"])
    models = small_models()
    alphas = alphas_for(models, demo)
    seeds = eval_seeds(0, 3)
    t_mw = int(demo.reward_steps()["microwave"])
    mid = [demo_start(demo, t_mw + 1)] * 3
    out = {}
    for workers in (1, 2):
        with KitchenEnvs(TASKS, 3, workers=workers, arm_std=0.1, max_steps=30, block=2) as envs:
            assert envs.workers == workers and envs.layout == ([[2, 1]] if workers == 1 else [[2], [1]])
            for name in ("replay", "switch_cls", "switch_vae", "fist"):
                agent = build_agent(name, models, agent_settings(cfg), alphas)
                out[workers, name] = _played(run_episodes(agent, demo, envs, seeds, 30, keep=2), agent)
            agent = build_agent("fist", models, agent_settings(cfg), alphas)
            eps = run_episodes(agent, demo, envs, seeds, 20, starts=mid, t0=t_mw + 1, tasks=("light switch",))
            out[workers, "probe"] = _played(eps, agent)
            if workers == 2:
                with pytest.raises(UserError, match="the agent refused to act"):
                    run_episodes(FailingAgent(), demo, envs, seeds, 5)
                unpicklable = build_agent("replay", models, agent_settings(cfg))
                unpicklable.hook = lambda: None
                with pytest.raises(ValueError, match="cannot be copied to the env workers"):
                    run_episodes(unpicklable, demo, envs, seeds, 5)
                again = build_agent("replay", models, agent_settings(cfg))  # the workers still serve after both errors
                assert _played(run_episodes(again, demo, envs, seeds, 30, keep=2), again)["dicts"] == \
                    out[2, "replay"]["dicts"]
    for key in ("replay", "switch_cls", "switch_vae", "fist", "probe"):
        one, two = out[1, key], out[2, key]
        assert one["dicts"] == two["dicts"], key
        assert one["traces"] == two["traces"], key
        np.testing.assert_array_equal(one["scores"], two["scores"], err_msg=key)
        for a, b in zip(one["positions"], two["positions"], strict=True):
            assert (a is None) == (b is None)
            if a is not None:
                np.testing.assert_array_equal(a, b, err_msg=key)
    first = out[1, "switch_vae"]
    assert [p is None for p in first["positions"]] == [False, False, True]                 # keep=2
    assert len(first["positions"][0]) == first["dicts"][0]["length"] + 1
    assert not np.allclose(first["positions"][0][1:, :7], first["positions"][1][1:, :7], atol=1e-3)  # 2 episodes
    policies = {p for k in ("switch_cls", "switch_vae") for tr in out[1, k]["traces"] for p in tr[0]}
    assert policies == {"skill", "gcbc"}                                                    # both policies played
    assert all(d["tasks"] == ["light switch"] and d["length"] <= 20 for d in out[1, "probe"]["dicts"])


def test_block_layout_depends_on_the_envs_and_block_only():
    """The blocks are dealt out to at most as many workers as there are blocks, contiguously."""
    from lit_switch.evaluation.envs import block_sizes

    assert block_sizes(23, 10) == [10, 10, 3] and block_sizes(4, 10) == [4] and block_sizes(0, 3) == []
    with pytest.raises(ValueError, match="block=0"):
        block_sizes(4, 0)
    with KitchenEnvs(TASKS, 3, workers=8, block=2) as envs:
        assert envs.workers == 2 and envs.layout == [[2], [1]] and list(envs.bounds) == [0, 2, 3]
