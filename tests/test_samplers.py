"""Pure index samplers on a ten-row layout, against hand-computed expectations (no torch).

Layout used throughout: lengths T = [3, 1, 3] -> rows
    episode 0: 0 1 2 3    episode 1: 4 5    episode 2: 6 7 8 9
row_end = [3 3 3 3 5 5 9 9 9 9], room (actions left) = [3 2 1 0 1 0 3 2 1 0];
rows 3, 5, 9 are the last states (their action row is padding).
"""

import subprocess
import sys

import numpy as np
import pytest

from lit_switch.data import samplers as S
from lit_switch.errors import UserError

LENGTHS = np.array([3, 1, 3])
ROW_END = np.array([3, 3, 3, 3, 5, 5, 9, 9, 9, 9])
ACTION_ROWS = {0, 1, 2, 4, 6, 7, 8}
N_DRAWS = 4000


@pytest.fixture
def table():
    return S.window_table(S.row_ends(LENGTHS))


def rng(seed=0):
    return np.random.default_rng(seed)


def test_layout():
    assert S.episode_starts(LENGTHS).tolist() == [0, 4, 6]
    assert S.row_ends(LENGTHS).tolist() == ROW_END.tolist()
    assert S.episode_of_rows(LENGTHS).tolist() == [0, 0, 0, 0, 1, 1, 2, 2, 2, 2]


def test_concat_pads_the_last_row_of_each_episode():
    states = [np.full((t + 1, 2), i, np.float32) for i, t in enumerate(LENGTHS)]
    actions = [np.ones((t, 3), np.float32) for t in LENGTHS]
    s, a, lengths = S.concat_episodes(states, actions)
    assert s.shape == (10, 2) and a.shape == (10, 3)
    assert s[:, 0].tolist() == [0, 0, 0, 0, 1, 1, 2, 2, 2, 2]
    assert np.flatnonzero(a[:, 0] == 0).tolist() == [3, 5, 9]
    assert lengths.tolist() == [3, 1, 3]
    with pytest.raises(UserError):
        S.concat_episodes([np.zeros((3, 2))], [np.zeros((3, 3))])


def test_window_table_counts(table):
    # rows with room >= n: n=0 all 10, n=1 the 7 action rows, n=2 {0,1,6,7}, n=3 {0,6}, n=4 none
    assert table.counts.tolist() == [10, 7, 4, 2, 0]
    assert [S.window_count(table, n) for n in (1, 2, 3, 4, 9)] == [7, 4, 2, 0, 0]
    with pytest.raises(UserError, match="long enough"):
        S.require_windows(table, 4, "test windows")


def test_skill_windows_stay_inside_episodes_and_are_uniform(table):
    s_rows, a_rows = S.skill_windows(table, 2, N_DRAWS, rng())
    assert s_rows.shape == (N_DRAWS, 3) and a_rows.shape == (N_DRAWS, 2)
    starts, counts = np.unique(s_rows[:, 0], return_counts=True)
    assert starts.tolist() == [0, 1, 6, 7]                 # the only windows of 2 actions
    assert np.allclose(counts / N_DRAWS, 0.25, atol=0.03)  # uniform over windows
    assert (s_rows[:, 1:] - s_rows[:, :-1] == 1).all() and (a_rows == s_rows[:, :2]).all()
    assert (ROW_END[s_rows[:, 0]] == ROW_END[s_rows[:, -1]]).all()  # one episode
    # H = 3: only rows 0 and 6; the goal column H = s_{t+3} is the episode's last state
    s3, _ = S.skill_windows(table, 3, 100, rng())
    assert set(s3[:, 0]) == {0, 6} and set(s3[:, 3]) == {3, 9}


def test_relabel_windows_goal_is_last_state_of_window(table):
    t, g = S.relabel_windows(table, (1, 3), N_DRAWS, rng())
    h = g - t + 1                                 # H' = goal - t + 1
    assert set(np.unique(h)) == {1, 2, 3}
    assert (t + h <= ROW_END[t]).all()            # action a_{t+H'-1} exists: inside the episode
    assert set(t[h == 3]) == {0, 6} and set(t[h == 2]) == {0, 1, 6, 7}
    assert set(t[h == 1]) == ACTION_ROWS
    # H' ~ U[1, 3] independent of where the window lies
    assert np.allclose(np.bincount(h)[1:] / N_DRAWS, 1 / 3, atol=0.03)


def test_bc_pairs_never_sample_padding(table):
    t = S.bc_pairs(table, N_DRAWS, rng())
    assert set(t) == ACTION_ROWS


def test_contrastive_pairs_hand_enumerated(table):
    a, p = S.contrastive_pairs(table, ROW_END, 2, N_DRAWS, rng())
    expected = {(0, 1), (0, 2), (1, 2), (1, 3), (2, 3), (4, 5), (6, 7), (6, 8), (7, 8), (7, 9), (8, 9)}
    assert set(zip(a.tolist(), p.tolist(), strict=True)) == expected  # never across 3|4 or 5|6


def test_classifier_thirds_and_replacements(table):
    for B, expected in ((9, [3, 3, 3]), (10, [4, 3, 3]), (256, [86, 85, 85])):
        ix = S.classifier_batch(table, (1, 3), B, 10, rng(B))
        assert np.bincount(ix.kind, minlength=3).tolist() == expected
        assert (ix.label == (ix.kind == 0)).all() and ix.label.dtype == np.float32
        assert not (ix.fake_state & ix.fake_goal).any()
        assert ((ix.fake_state | ix.fake_goal) == (ix.kind == 2)).all()
    ix = S.classifier_batch(table, (1, 3), 3000, 10, rng())
    pos = ix.kind == 0
    h = ix.goal[pos] - ix.state[pos] + 1
    assert ((h >= 1) & (h <= 3)).all() and (ROW_END[ix.state[pos]] == ROW_END[ix.goal[pos]]).all()
    # buffer negatives draw from every row, the padding-action rows (last states) included
    buf = ix.kind == 1
    assert set(ix.state[buf]) | set(ix.goal[buf]) == set(range(10))
    # state and goal each replaced about half of the time among fakes
    fake = ix.kind == 2
    assert abs(ix.fake_state[fake].mean() - 0.5) < 0.05


def test_determinism_per_seed(table):
    a = S.classifier_batch(table, (1, 3), 64, 10, rng(7))
    b = S.classifier_batch(table, (1, 3), 64, 10, rng(7))
    c = S.classifier_batch(table, (1, 3), 64, 10, rng(8))
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x, y)
    assert not np.array_equal(a.state, c.state)
    assert np.array_equal(S.skill_windows(table, 2, 32, rng(3))[0], S.skill_windows(table, 2, 32, rng(3))[0])


def test_fake_state_distributions():
    states = np.array([[0.0, 10.0], [1.0, 20.0]], np.float32)
    low, high = S.fake_state_params(states, "uniform", 0.1)
    assert np.allclose(low, [-0.1, 9.0]) and np.allclose(high, [1.1, 21.0])
    x = S.fake_states((low, high), "uniform", 1000, rng())
    assert x.shape == (1000, 2) and (x >= low).all() and (x <= high).all()
    mean, scale = S.fake_state_params(states, "gaussian", 0.0)
    assert np.allclose(mean, [0.5, 15.0]) and np.allclose(scale, [0.5, 5.0])
    with pytest.raises(UserError, match="fake-state"):
        S.fake_state_params(states, "bogus", 0.1)


def test_split_by_episode():
    train, val = S.split_episodes(10, 0.2, seed=0)
    assert len(val) == 2 and len(train) == 8
    assert set(train).isdisjoint(val) and set(train) | set(val) == set(range(10))
    assert np.array_equal(val, S.split_episodes(10, 0.2, seed=0)[1])
    assert any(not np.array_equal(val, S.split_episodes(10, 0.2, seed=s)[1]) for s in range(1, 5))
    assert len(S.split_episodes(10, 0.0, seed=0)[1]) == 0
    assert len(S.split_episodes(10, 0.01, seed=0)[1]) == 1  # at least one when asked for
    with pytest.raises(UserError):
        S.split_episodes(1, 0.5, seed=0)
    with pytest.raises(UserError):
        S.split_episodes(10, 1.0, seed=0)


def test_demo_count():
    assert S.demo_count(256, 0.02) == 5     # paper C.2: 2% of a GCBC batch
    assert S.demo_count(100, 0.001) == 1    # never rounds a requested share to nothing
    assert S.demo_count(10, 0.0) == 0
    assert S.demo_count(10, 1.0) == 10
    with pytest.raises(UserError):
        S.demo_count(10, 1.5)


def test_samplers_do_not_import_torch():
    code = "import sys, lit_switch.data.samplers; print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
