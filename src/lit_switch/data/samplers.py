"""Pure index samplers: episode boundaries + a numpy Generator -> index arrays (no torch).

Flat layout (what every sampler indexes). Episodes are concatenated row-wise: episode i, with
T_i actions, owns the T_i + 1 rows ``[start_i, start_i + T_i]``; row r holds state s_r and,
except for the episode's last row, the action a_r taken in it. The action array is padded to
the same number of rows, and its pad row (the last row of each episode, ``r == row_end[r]``)
is never sampled. So for a window starting at row t, state s_{t+k} is row t + k and action
a_{t+k} is row t + k, as in the paper's notation.

Everything is derived from ``row_end`` (N,): for each row, the row of its episode's last
state. ``room = row_end - row`` is the number of actions left from that row, so a window of
n actions a_t..a_{t+n-1} (and states s_t..s_{t+n}) fits iff ``room[t] >= n``: no window ever
crosses an episode boundary. ``window_table`` sorts rows by room once; the rows with
room >= n are then a prefix of that order, which makes exact uniform sampling of windows
with a per-sample horizon one vectorised lookup (no per-sample loop).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from lit_switch.errors import UserError

FAKE_DISTRIBUTIONS = ("uniform", "gaussian")


# --- layout -------------------------------------------------------------------------------

def episode_starts(lengths: np.ndarray) -> np.ndarray:
    """(E,) first row of each episode: start_i = sum_{k<i} (T_k + 1)."""
    lengths = np.asarray(lengths, dtype=np.int64)
    return np.concatenate([[0], np.cumsum(lengths + 1)[:-1]]).astype(np.int64)


def row_ends(lengths: np.ndarray) -> np.ndarray:
    """(N,) for every row, the row of its episode's last state (N = sum(T_i + 1))."""
    lengths = np.asarray(lengths, dtype=np.int64)
    ends = episode_starts(lengths) + lengths
    return np.repeat(ends, lengths + 1)


def episode_of_rows(lengths: np.ndarray) -> np.ndarray:
    """(N,) the episode index of every row."""
    lengths = np.asarray(lengths, dtype=np.int64)
    return np.repeat(np.arange(len(lengths)), lengths + 1)


def concat_episodes(states: list[np.ndarray], actions: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stack episodes in the flat layout.

    states[i] (T_i + 1, d), actions[i] (T_i, a) -> states (N, d), actions (N, a) with a zero
    pad row at each episode's last row, lengths (E,) = T_i.
    """
    if not states:
        raise UserError("no episodes to sample from: check the dataset path and the task filter")
    lengths = np.array([len(a) for a in actions], dtype=np.int64)
    for s, a in zip(states, actions, strict=True):
        if len(s) != len(a) + 1:
            raise UserError(f"episode has {len(s)} states for {len(a)} actions: expected one state more than actions")
    pad = np.zeros((1, actions[0].shape[1]), dtype=actions[0].dtype)
    flat_actions = np.concatenate([np.concatenate([a, pad]) for a in actions])
    return np.concatenate(states), flat_actions, lengths


# --- windows ------------------------------------------------------------------------------

class WindowTable(NamedTuple):
    """Rows sorted by the number of actions left in their episode (descending).

    order (N,): row ids; counts (max_room + 2,): counts[n] = number of rows with room >= n.
    """

    order: np.ndarray
    counts: np.ndarray


def window_table(row_end: np.ndarray) -> WindowTable:
    room = row_end - np.arange(len(row_end))
    order = np.argsort(-room, kind="stable")
    counts = np.bincount(room, minlength=room.max() + 2)[::-1].cumsum()[::-1]  # room >= n
    return WindowTable(order=order, counts=counts)


def window_count(table: WindowTable, n_actions: int) -> int:
    """Number of windows with n_actions actions that fit inside an episode."""
    return int(table.counts[n_actions]) if n_actions < len(table.counts) else 0


def require_windows(table: WindowTable, n_actions: int, what: str) -> None:
    if window_count(table, n_actions) == 0:
        longest = len(table.counts) - 2
        raise UserError(f"no episode is long enough for {what} ({n_actions} actions; the longest has {longest}): lower the horizon or use longer episodes")


def sample_window_starts(table: WindowTable, n_actions: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(B,) start rows t, uniform over the windows of n_actions[b] actions that fit.

    Each window holds actions a_t..a_{t+n-1} and states s_t..s_{t+n} (rows t..t+n).
    """
    n_actions = np.asarray(n_actions, dtype=np.int64)
    counts = table.counts[n_actions]
    j = np.floor(rng.random(n_actions.shape) * counts).astype(np.int64)
    return table.order[j]


def skill_windows(table: WindowTable, horizon: int, batch_size: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Skill VAE windows (Sec. 2.2): H actions a_t..a_{t+H-1} and the H + 1 states s_t..s_{t+H}.

    Returns state rows (B, H + 1) and action rows (B, H). The inverse skill dynamics goal is a
    column of the state rows (config ``skill_vae.goal_offset``: H - 1 as in eq. 2, or H as in
    the public FIST code), so both choices use the same windows.
    """
    t = sample_window_starts(table, np.full(batch_size, horizon), rng)
    return t[:, None] + np.arange(horizon + 1), t[:, None] + np.arange(horizon)


def relabel_windows(table: WindowTable, horizon_range: tuple[int, int], batch_size: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Hindsight-relabelled windows (Algorithm 1, GCBC; Algorithm 5, classifier positives).

    H' ~ U[H_min, H_max] (inclusive) per sample; the sub-trajectory (s_t, a_t, ..,
    s_{t+H'-1}, a_{t+H'-1}) lies inside one episode. Returns (t (B,), goal rows
    g = t + H' - 1 (B,)): the target action of GCBC is row t.
    """
    lo, hi = horizon_range
    h = rng.integers(lo, hi + 1, size=batch_size)
    t = sample_window_starts(table, h, rng)
    return t, t + h - 1


def bc_pairs(table: WindowTable, batch_size: int, rng: np.random.Generator) -> np.ndarray:
    """(B,) rows t of (s_t, a_t) pairs, uniform over all real (non-pad) actions."""
    return sample_window_starts(table, np.ones(batch_size, dtype=np.int64), rng)


def contrastive_pairs(table: WindowTable, row_end: np.ndarray, horizon: int, batch_size: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Anchor s_t and positive s_{t+k}, 1 <= k <= H, in the SAME episode (App. A.2).

    The anchor is uniform over rows that have a successor in their episode; k is uniform
    over 1..min(H, steps left). The other positives of the batch are the negatives (InfoNCE).
    Returns (anchor rows (B,), positive rows (B,)).
    """
    t = bc_pairs(table, batch_size, rng)
    kmax = np.minimum(horizon, row_end[t] - t)
    k = 1 + np.floor(rng.random(batch_size) * kmax).astype(np.int64)
    return t, t + k


class ClassifierIndices(NamedTuple):
    """One classifier batch (Algorithm 5), all (B,).

    state, goal: rows into the buffer (for a fake slot the row is a placeholder);
    label: 1 for positives; kind: 0 positive, 1 buffer negative, 2 fake negative;
    fake_state / fake_goal: where the datamodule puts a state drawn from sigma(s).
    """

    state: np.ndarray
    goal: np.ndarray
    label: np.ndarray
    kind: np.ndarray
    fake_state: np.ndarray
    fake_goal: np.ndarray


def classifier_batch(table: WindowTable, horizon_range: tuple[int, int], batch_size: int, n_rows: int, rng: np.random.Generator) -> ClassifierIndices:
    """Algorithm 5 with exact thirds instead of a per-sample coin (the paper: 'equally contained').

    Every sample starts as a positive (s_t, g = s_{t+H'-1}), H' ~ U[H_min, H_max]. Kind 1
    replaces the state OR the goal (fair coin) by a uniformly random row of the buffer; kind 2
    replaces it by a fake state (the slot is flagged, the state drawn by ``fake_states``).
    Kinds are exact thirds of the batch (B mod 3 extra go to kinds 0, 1), shuffled.
    """
    state, goal = relabel_windows(table, horizon_range, batch_size, rng)
    kind = rng.permutation(np.arange(batch_size) % 3)
    replace_goal = rng.random(batch_size) < 0.5
    random_rows = rng.integers(0, n_rows, size=batch_size)
    buffer_neg = kind == 1
    state = np.where(buffer_neg & ~replace_goal, random_rows, state)
    goal = np.where(buffer_neg & replace_goal, random_rows, goal)
    fake = kind == 2
    return ClassifierIndices(
        state=state,
        goal=goal,
        label=(kind == 0).astype(np.float32),
        kind=kind,
        fake_state=fake & ~replace_goal,
        fake_goal=fake & replace_goal,
    )


# --- sigma(s): fake states of the classifier ------------------------------------------------

def fake_state_params(states: np.ndarray, distribution: str, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """Parameters of sigma(s) from the buffer's states (N, d).

    uniform: per-dimension box [min - margin * range, max + margin * range] -> (low, high);
    gaussian: per-dimension N(mean, ((1 + margin) * std)^2) -> (mean, scale).
    """
    if distribution == "uniform":
        lo, hi = states.min(0), states.max(0)
        width = hi - lo
        return (lo - margin * width).astype(np.float32), (hi + margin * width).astype(np.float32)
    if distribution == "gaussian":
        return states.mean(0).astype(np.float32), ((1 + margin) * states.std(0)).astype(np.float32)
    raise UserError(f"unknown fake-state distribution {distribution!r}: use one of {', '.join(FAKE_DISTRIBUTIONS)}")


def fake_states(params: tuple[np.ndarray, np.ndarray], distribution: str, n: int, rng: np.random.Generator) -> np.ndarray:
    """(n, d) float32 states drawn from sigma(s) (see ``fake_state_params``)."""
    a, b = params
    if distribution == "uniform":
        return rng.uniform(a, b, size=(n, len(a))).astype(np.float32)
    return rng.normal(a, b, size=(n, len(a))).astype(np.float32)


# --- splits and demo mixing ---------------------------------------------------------------

def split_episodes(n_episodes: int, val_fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Seeded split by episode: (train ids, val ids), sorted and disjoint.

    n_val = round(val_fraction * E), at least 1 when val_fraction > 0, and never all of them.
    """
    if not 0.0 <= val_fraction < 1.0:
        raise UserError(f"val_fraction={val_fraction} is outside [0, 1): use e.g. 0.05")
    n_val = 0 if val_fraction == 0 else max(1, int(round(val_fraction * n_episodes)))
    if n_val >= n_episodes:
        raise UserError(f"{n_episodes} episode(s) cannot be split with val_fraction={val_fraction}: use more episodes or val_fraction=0")
    perm = np.random.default_rng(seed).permutation(n_episodes)
    return np.sort(perm[n_val:]), np.sort(perm[:n_val])


def demo_count(batch_size: int, demo_share: float) -> int:
    """Rows of each batch drawn from the target demos (paper C.2: 2% for GCBC fine-tuning).

    round(B * share), at least 1 when share > 0; share 1 means demo batches only.
    """
    if not 0.0 <= demo_share <= 1.0:
        raise UserError(f"demo_share={demo_share} is outside [0, 1]: use e.g. 0.02")
    if demo_share == 0:
        return 0
    return min(batch_size, max(1, int(round(batch_size * demo_share))))
