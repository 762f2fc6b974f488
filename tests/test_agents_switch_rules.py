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
