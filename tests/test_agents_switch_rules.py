"""The switching rules beyond the paper's (agents/switch.py ``sticky``): hysteresis and a minimum dwell."""

import numpy as np

from lit_switch.agents.switch import sticky


def _run(scores, threshold=0.5, hysteresis=0.0, dwell=0):
    """The policy over a score sequence of one env, as SwitchAgent.stick steps it."""
    cur, held = np.array([scores[0] >= threshold]), np.zeros(1, dtype=int)
    out = [bool(cur[0])]
    for s in scores[1:]:
        s = np.array([s])
        cur, held = sticky(s >= threshold, s, cur, held, threshold, hysteresis, dwell)
        out.append(bool(cur[0]))
    return out


def test_no_hysteresis_and_no_dwell_is_the_papers_rule():
    scores = [0.6, 0.4, 0.55, 0.45, 0.7, 0.2]
    assert _run(scores) == [s >= 0.5 for s in scores]


def test_hysteresis_ignores_a_score_hovering_at_the_threshold():
    flicker = [0.6, 0.45, 0.55, 0.42, 0.58, 0.35, 0.3, 0.52, 0.65]
    assert _run(flicker) == [True, False, True, False, True, False, False, True, True]  # 6 changes
    # band 0.1: hand back only below 0.4, take over only from 0.6
    assert _run(flicker, hysteresis=0.1) == [True, True, True, True, True, False, False, False, True]


def test_dwell_holds_a_policy_for_its_steps_after_a_change():
    alternate = [0.6, 0.4] * 6
    got = _run(alternate, dwell=3)
    assert got == [True, True, True, False, False, False, True, True, True, False, False, False]
    changes = [i for i in range(1, len(got)) if got[i] != got[i - 1]]
    assert np.all(np.diff(changes) >= 3)  # no policy runs fewer than 3 steps between changes


def test_envs_are_independent():
    use = np.array([True, False, True])
    score = np.array([0.9, 0.1, 0.9])
    new, held = sticky(use, score, np.array([False, False, True]), np.array([5, 0, 2]), 0.5, 0.0, 3)
    assert new.tolist() == [True, False, True] and held.tolist() == [0, 1, 3]


class _FakeVAE:
    """A skill VAE whose decoder outputs the goal's first coordinate: right where the demo's action is that."""

    class hparams:  # noqa: N801 - mimics the module's hparams attribute
        horizon = 3

    def infer_z(self, state, goal, sample=False):
        return goal[:, :1]

    def decode(self, state, z):
        return z.expand(-1, 2)


class _FakeGCBC:
    def act(self, state, goal):
        return state[:, :1].expand(-1, 2)  # the state's first coordinate


def test_the_relative_scan_labels_the_windows_where_the_skills_reproduce_the_demo_better():
    """switch_rel: each window's mean squared action error of the skills against GCBC's, at its end."""
    import torch

    from lit_switch.agents.build import AGENT_ROLES, AGENTS
    from lit_switch.agents.scan import relative_scan

    T, H = 8, 3
    states = torch.arange(T + 1, dtype=torch.float32)[:, None].repeat(1, 2)  # s_i = (i, i)
    # actions: the skills' output (the subgoal s_{i+3}'s coordinate) for i < 4, then GCBC's (i)
    actions = torch.tensor([[min(i + H, T)] * 2 if i < 4 else [i] * 2 for i in range(T)], dtype=torch.float32)
    labels, scores = relative_scan(_FakeVAE(), _FakeGCBC(), states, actions)
    assert np.isnan(scores[: H - 1]).all() and not labels[: H - 1].any()  # no window ends before s_2
    # windows t = 0..5 end at t + 2; per state the gap (skills - GCBC) is -18 on 0..3, then 18, 18, 8, 2:
    # window 2..4 still favours the skills (mean -6), window 3..5 no longer (6)
    assert labels[H - 1:T].tolist() == [True, True, True, False, False, False]
    assert scores[H + 1] == -6.0 and scores[H + 2] == 6.0
    assert scores[H - 1] == -18.0  # window 0..2: skills exact, GCBC off by 3 in both dims at each step
    assert "switch_rel" in AGENT_ROLES and "switch_rel" not in AGENTS  # beside the paper's rows, not in them


def test_a_stall_hands_over_to_the_other_policy_for_h_steps_then_the_rule_decides_again():
    """switch.stall N: after N steps in which the retrieved index has not passed its furthest, the
    other policy acts for the skills' horizon H (3 here), per env, then the rule's choice again."""
    import pytest

    from lit_switch.agents.switch import SwitchAgent

    agent = object.__new__(SwitchAgent)  # hand_over reads only its own counters, stall and horizon
    agent.stall, agent.horizon = 2, 3
    agent.furthest, agent.since, agent.handover = np.full(2, -1), np.zeros(2, int), np.zeros(2, int)
    use = np.array([False, True])
    got = [agent.hand_over(use, np.array(idx)).tolist()
           for idx in ([0, 0], [1, 0], [1, 0], [1, 1], [1, 2], [1, 3], [1, 4], [1, 5], [1, 5])]
    # env 0 stops at index 1: two steps without growth, three of the other policy, then the rule;
    # a stall still there two steps later hands over again
    assert [g[0] for g in got] == [False, False, False, True, True, True, False, True, True]
    # env 1 stalls at index 0 (its rule: the skills), GCBC for 3 steps, then it advances
    assert [g[1] for g in got] == [True, True, False, False, False, True, True, True, True]
    with pytest.raises(ValueError, match="stall >= 0"):
        SwitchAgent("switch_rel", "rel", _FakeVAE(), _FakeGCBC(), {}, stall=-1)
