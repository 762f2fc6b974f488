"""Agents on hand-made inputs: retrieval and look-ahead, the demo scan, each switching decision,
and batched acting equal to acting env by env (no env, no registry)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
import torch

from lit_switch.agents.build import AGENTS, VARIANTS, build_agent
from lit_switch.agents.retrieval import GoalRetriever
from lit_switch.agents.scan import calibrate_alpha, scan_demo
from lit_switch.agents.switch import SwitchAgent
from lit_switch.components import BC, GCBC, Classifier, Distance, SkillVAE
from lit_switch.config import load_config
from lit_switch.data.trajectory import Trajectory
from lit_switch.errors import UserError
from lit_switch.kitchen.tasks import SUBTASKS
from lit_switch.stages.resolve import agent_settings

D = 30  # positions view


def line_demo(T: int = 20) -> Trajectory:
    """Demo whose state i is i * e_0 in the positions view (observation column 0); action i = i/100."""
    obs = np.zeros((T + 1, 59), np.float32)
    obs[:, 0] = np.arange(T + 1)
    acts = np.tile((np.arange(T) / 100.0)[:, None], (1, 9)).astype(np.float32)
    return Trajectory(obs, acts, np.zeros(T, np.float32), np.zeros((T, len(SUBTASKS)), bool), None, ("microwave",))


def positions(x0: list[float], x1: list[float] | None = None) -> torch.Tensor:
    s = torch.zeros(len(x0), D)
    s[:, 0] = torch.tensor(x0)
    if x1 is not None:
        s[:, 1] = torch.tensor(x1)
    return s


class Identity:
    def normalize(self, s):
        return s


def test_retrieval_nearest_then_h_steps_ahead_clipped_to_the_end():
    demo = positions(list(range(21)))
    r = GoalRetriever(demo, horizon=10, metric="euclidean", normalizer=Identity())
    idx, goal = r.lookup(positions([7.2, 15.6, -3.0, 40.0]))
    assert idx.tolist() == [7, 16, 0, 20]
    assert goal.tolist() == [17, 20, 10, 20]


def test_learned_retrieval_uses_the_embedding_not_the_raw_state():
    demo = positions(list(range(21)), [20 - i for i in range(21)])   # coordinate 1 runs backwards
    emb = SimpleNamespace(embed=lambda s: s[..., 1:2])                # h(s) sees coordinate 1 only
    r = GoalRetriever(demo, horizon=3, metric="learned", distance=emb)
    idx, goal = r.lookup(positions([7.0], [8.0]))                     # raw nearest is 7; under h it is 12
    assert idx.tolist() == [12] and goal.tolist() == [15]
    with pytest.raises(UserError, match="retrieval.metric"):
        GoalRetriever(demo, 3, "cosine", normalizer=Identity())
    with pytest.raises(UserError, match="needs a distance model"):
        GoalRetriever(demo, 3, "learned")


class StubVAE:
    """reconstruction_error of a window = 0.1 x its first state's coordinate 0 (= its start)."""

    hparams = SimpleNamespace(horizon=3)

    def reconstruction_error(self, states, actions):
        assert states.shape[1] == 3 and actions.shape[1] == 3
        return 0.1 * states[:, 0, 0]


def test_scan_labels_the_terminal_state_of_each_window_below_alpha():
    demo = line_demo(10)
    s = torch.as_tensor(demo.observations[:, :D]) * 0
    s[:, 0] = torch.arange(11.0)
    labels, errors = scan_demo(StubVAE(), s, torch.as_tensor(demo.actions), alpha=0.25)
    # windows t = 0..7 (T - H = 7), error 0.1 t, terminal state t + 2
    assert labels.tolist() == [False, False, True, True, True] + [False] * 6
    np.testing.assert_allclose(errors[2:10], 0.1 * np.arange(8), rtol=1e-6)
    assert np.isnan(errors[[0, 1, 10]]).all()
    assert calibrate_alpha(StubVAE(), s[None, :3].expand(4, -1, -1) + torch.arange(4.0)[:, None, None],
                           torch.zeros(4, 3, 9), 2.0) == pytest.approx(0.3)    # 2 x mean(0, .1, .2, .3)


def small_models(seed: int = 0) -> dict:
    torch.manual_seed(seed)
    m = {"skills": SkillVAE(D, hidden=32, decoder_layers=2, prior_layers=2),
         "distance": Distance(D, hidden=32), "gcbc": GCBC(D, hidden=32), "bc": BC(D, hidden=32),
         "classifier": Classifier(D, hidden=32)}
    m["scan_vae"] = m["skills"]
    torch.manual_seed(seed + 1)
    m["scan_oldvae"] = SkillVAE(D, hidden=32, decoder_layers=2, prior_layers=2)
    for v in m.values():
        v.eval()
    return m


def random_demo(T: int = 40, seed: int = 0) -> Trajectory:
    rng = np.random.default_rng(seed)
    obs = np.cumsum(rng.normal(scale=0.1, size=(T + 1, 59)), axis=0).astype(np.float32)
    acts = np.tanh(rng.normal(size=(T, 9))).astype(np.float32)
    return Trajectory(obs, acts, np.zeros(T, np.float32), np.zeros((T, len(SUBTASKS)), bool), None, ("microwave",))


def alphas_for(models, demo) -> dict:
    """A median-error alpha per scanning VAE, so both policies act during the test."""
    s = torch.as_tensor(demo.observations[:, :D])
    out = {}
    for name, role in (("switch_vae", "scan_vae"), ("switch_oldvae", "scan_oldvae")):
        _, err = scan_demo(models[role], s, torch.as_tensor(demo.actions), 0.0)
        out[name] = float(np.nanmedian(err))
    return {**out, "switch_vae_stall": out["switch_vae"]}  # the stall variant scans as switch_vae does


@pytest.mark.parametrize("name", AGENTS + tuple(VARIANTS))
def test_batched_acting_equals_acting_env_by_env(name):
    cfg = load_config(["retrieval.metric=learned", "fist.replan_every=2"])  # learned: the distance net in the loop
    models, demo = small_models(), random_demo()
    seeds = [11, 12, 13, 14]
    rng = np.random.default_rng(3)
    obs_seq = [demo.observations[rng.integers(0, 41, 4)] + rng.normal(scale=0.05, size=(4, 59)) for _ in range(6)]
    alphas = alphas_for(models, demo)
    batched = build_agent(name, models, agent_settings(cfg), alphas)
    batched.reset(demo, seeds)
    got = np.stack([batched.act(o) for o in obs_seq])                          # (steps, N, 9)
    for i, seed in enumerate(seeds):
        single = build_agent(name, models, agent_settings(cfg), alphas)
        single.reset(demo, [seed])
        one = np.stack([single.act(o[i : i + 1])[0] for o in obs_seq])
        np.testing.assert_allclose(got[:, i], one, atol=1e-5, err_msg=f"{name} env {i}")
        assert batched.traces[i].policy == single.traces[0].policy
        assert batched.traces[i].index == single.traces[0].index
    assert np.isfinite(got).all() and np.abs(got).max() <= 1.0
    assert all(len(tr.policy) == len(obs_seq) for tr in batched.traces)
    if name in ("switch_vae", "switch_oldvae", "switch_vae_stall"):  # both policies acted in the batch
        assert {p for tr in batched.traces for p in tr.policy} == {"skill", "gcbc"}


def test_skill_policy_replans_every_k_steps_and_after_a_pause():
    from lit_switch.agents.skills import SkillPolicy

    vae = small_models()["skills"]
    calls = []
    hook = vae.prior.register_forward_hook(lambda mod, args, out: calls.append(len(args[0])))
    try:
        sp = SkillPolicy(vae, replan_every=3, sample_z=True)
        sp.reset([1, 2])
        s = torch.zeros(2, D)
        rows = np.arange(2)
        for _ in range(4):
            sp.act(s, s, rows)
        assert calls == [2, 2]                          # steps 0 and 3
        sp.pause(np.array([True, False]))               # env 0 acted with GCBC
        sp.act(s, s, rows)
        assert calls == [2, 2, 1]                       # env 0 re-plans at once, env 1 keeps its z
    finally:
        hook.remove()


def test_other_seed_other_skill_samples_and_mean_z_is_seed_free():
    cfg = load_config(["fist.sample_z=true"])
    models, demo = small_models(), random_demo()
    obs = demo.observations[[5, 5]]
    a = build_agent("fist", models, agent_settings(cfg))
    a.reset(demo, [1, 2])
    out = a.act(obs)
    assert not np.allclose(out[0], out[1])                    # same state, other noise stream
    cfg = load_config(["fist.sample_z=false"])
    b = build_agent("fist", models, agent_settings(cfg))
    b.reset(demo, [1, 2])
    out = b.act(obs)
    np.testing.assert_allclose(out[0], out[1], atol=1e-6)


class ConstPolicy(torch.nn.Module):
    """act returns a constant action; stands in for GCBC (value -0.5) and the skill decoder (+0.5)."""

    def __init__(self, value: float):
        super().__init__()
        self.value = value
        self.hparams = SimpleNamespace(state_view="positions", z_dim=2, action_dim=9, horizon=3)

    def act(self, state, goal):
        return torch.full((len(state), 9), self.value)

    def normalize(self, s):
        return s

    def prior(self, s, g):
        return torch.zeros(len(s), 2), torch.zeros(len(s), 2)

    def decode(self, s, z):
        return torch.full((len(s), 9), self.value)


def test_switch_cls_uses_skills_exactly_where_the_classifier_clears_the_threshold():
    demo = line_demo(20)
    clf = SimpleNamespace(score=lambda s, g: g[:, 0] / 20.0)    # f(s, g) = progress of the subgoal
    args = {"horizon": 10, "metric": "euclidean", "normalizer": Identity()}
    agent = SwitchAgent("switch_cls", "cls", ConstPolicy(0.5), ConstPolicy(-0.5), args, classifier=clf, threshold=0.6)
    agent.reset(demo, [0, 1, 2])
    obs = demo.observations[[0, 2, 9]]                        # subgoals 10, 12, 19: f = 0.5, 0.6, 0.95
    a = agent.act(obs)
    assert [tr.policy[0] for tr in agent.traces] == ["gcbc", "skill", "skill"]
    np.testing.assert_allclose(a[:, 0], [-0.5, 0.5, 0.5])
    np.testing.assert_allclose([tr.score[0] for tr in agent.traces], [0.5, 0.6, 0.95], rtol=1e-6)
    assert [tr.goal[0] for tr in agent.traces] == [10, 12, 19]


def test_switch_vae_follows_the_scan_label_of_the_retrieved_subgoal():
    demo = line_demo(20)
    vae = ConstPolicy(0.5)
    args = {"horizon": 3, "metric": "euclidean", "normalizer": Identity()}
    agent = SwitchAgent("switch_vae", "vae", vae, ConstPolicy(-0.5), args, scan_vae=StubVAE(), alpha=0.55)
    agent.reset(demo, [0, 1, 2])
    # windows t = 0..17 with error 0.1 t end at t + 2: labels True for states 2..7 (t <= 5)
    assert agent.labels[2:8].all() and not agent.labels[8:].any() and not agent.labels[:2].any()
    obs = demo.observations[[0, 4, 6]]                         # subgoals 3, 7, 9
    a = agent.act(obs)
    assert [tr.policy[0] for tr in agent.traces] == ["skill", "skill", "gcbc"]
    np.testing.assert_allclose(a[:, 0], [0.5, 0.5, -0.5])


def test_replay_plays_the_demo_actions_then_zeros():
    demo = line_demo(3)
    agent = build_agent("replay", {}, agent_settings(load_config()))
    agent.reset(demo, [0, 1])
    out = [agent.act(np.zeros((2, 59)))[:, 0] for _ in range(5)]
    np.testing.assert_allclose(np.stack(out), [[0, 0], [0.01, 0.01], [0.02, 0.02], [0, 0], [0, 0]], atol=1e-7)


def test_nn_acts_with_the_demo_action_at_the_nearest_demo_state():
    demo = line_demo(10)  # state i = i * e_0, action i = i / 100; the last state has no action of its own
    agent = build_agent("nn", {}, agent_settings(load_config()))
    agent.reset(demo, [0, 1, 2])
    obs = np.zeros((3, 59))
    obs[:, 0] = [3.2, 7.9, 12.0]
    a = agent.act(obs)
    np.testing.assert_allclose(a[:, 0], [0.03, 0.08, 0.09], atol=1e-7)
    assert agent.traces[1].index == [8] and agent.traces[2].index == [10]


def test_unknown_agent_is_a_user_error():
    with pytest.raises(UserError, match=r"unknown agent\(s\) \['oracle'\]"):
        build_agent("oracle", {}, agent_settings(load_config()))


def test_the_stall_variant_is_switch_vae_with_its_own_stall_and_the_others_keep_theirs():
    """switch_vae_stall: the VAE scan with the hand-over after switch.vae_stall steps, whatever
    switch.stall gives the paper's switches (0: their rule as printed)."""
    from lit_switch.errors import UserError
    from lit_switch.stages.resolve import check_settings

    models = small_models()
    alphas = alphas_for(models, random_demo())
    cfg = load_config(["retrieval.metric=learned"])
    built = {n: build_agent(n, models, agent_settings(cfg), alphas) for n in ("switch_vae", "switch_vae_stall")}
    assert built["switch_vae"].stall == 0 and built["switch_vae_stall"].stall == 20
    assert built["switch_vae_stall"].scan_vae is built["switch_vae"].scan_vae  # the same fine-tuned scan
    cfg = load_config(["retrieval.metric=learned", "switch.vae_stall=7", "switch.stall=3"])
    assert build_agent("switch_vae_stall", models, agent_settings(cfg), alphas).stall == 7
    assert build_agent("switch_vae", models, agent_settings(cfg), alphas).stall == 3
    with pytest.raises(UserError, match="switch.vae_stall=0: must be >= 1"):
        check_settings(load_config(["switch.vae_stall=0"]))


def test_the_stall_variant_takes_the_alpha_of_the_fine_tuned_scan(monkeypatch):
    """scan_alphas: switch_vae_stall gets switch_vae's calibration (the same VAE, the same windows)."""
    from lit_switch.agents.scan import windows
    from lit_switch.evaluation import assemble

    models, demo = small_models(), random_demo()
    monkeypatch.setattr(assemble, "is_finetuned", lambda store, uri: True)

    def demo_windows(H):
        ws, wa, _ = windows(torch.as_tensor(demo.observations[:, :D]), torch.as_tensor(demo.actions), H)
        return ws, wa

    got = assemble.scan_alphas(None, agent_settings(load_config()), models, {"scan_vae": "x"},
                               ["switch_vae_stall"], None, demo_windows)
    assert list(got) == ["switch_vae_stall"] and got["switch_vae_stall"]["calibrated_on"] == "demo"
    both = assemble.scan_alphas(None, agent_settings(load_config()), models, {"scan_vae": "x"},
                                ["switch_vae", "switch_vae_stall"], None, demo_windows)
    assert both["switch_vae"] == both["switch_vae_stall"] == got["switch_vae_stall"]


def test_the_stall_variant_acts_as_switch_vae_under_the_global_stall():
    """switch_vae_stall at N acts step for step as switch_vae with switch.stall=N (the development
    sweep's setting), so the declared row is the rule that was measured."""
    models, demo = small_models(), random_demo()
    alphas = alphas_for(models, demo)
    rng = np.random.default_rng(5)
    obs_seq = [demo.observations[np.full(3, 7)] + rng.normal(scale=0.01, size=(3, 59)) for _ in range(30)]
    acted = {}
    for name, over in (("switch_vae", ["switch.stall=4"]), ("switch_vae_stall", ["switch.vae_stall=4"])):
        agent = build_agent(name, models, agent_settings(load_config(over)), alphas)
        agent.reset(demo, [1, 2, 3])
        acted[name] = (np.stack([agent.act(o) for o in obs_seq]), [tr.policy for tr in agent.traces])
    np.testing.assert_array_equal(acted["switch_vae"][0], acted["switch_vae_stall"][0])
    assert acted["switch_vae"][1] == acted["switch_vae_stall"][1]
    plain = build_agent("switch_vae", models, agent_settings(load_config()), alphas)
    plain.reset(demo, [1, 2, 3])
    for o in obs_seq:
        plain.act(o)
    assert [tr.policy for tr in plain.traces] != acted["switch_vae"][1]  # the hand-over changed who acted
