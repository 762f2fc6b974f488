"""Held-out sequences: 4-subtask sequences that no choice has seen, half in play and half not.

Each protocol draws its own from its own seed (``paper.heldout.test_seed`` / ``dev_seed``):
- **in play**: a chain the play data holds in that exact order, other than the paper's five tasks;
- **not in play**: a sequence whose set play lacks, or a play set in an order play never shows.
Candidates are shuffled by ``numpy.random.default_rng([seed, TAG])`` and taken in that order while
``performable(sequence)`` (the scripted expert does it) holds, skipping what the other protocol or
``exclude`` (the unseen orders already read) holds. The draw depends on the play chains, the seed
and ``performable`` alone. ``make paper`` passes the world's own demonstrator (the one that records
its test demos), so two worlds with the same play sets draw the same sequences in play but may
differ outside it, where one demonstrator fails an order the other performs (the human world's
test draw outside play differs from the default world's: docs/protocol.md, "Held-out sequences").
Pure but for ``performable``, which the caller supplies.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from itertools import permutations

import numpy as np

from lit_switch.errors import UserError
from lit_switch.kitchen.tasks import SUBTASKS, TARGET_TASKS, short_name

TAG = 0x4E1D


def candidates(play_chains: Iterable[tuple[str, ...]]) -> tuple[list[tuple[str, ...]], list[tuple[str, ...]]]:
    """(in play, not in play) 4-subtask sequences, each sorted by short name (the order the rng shuffles)."""
    play = {tuple(c) for c in play_chains}
    targets = set(TARGET_TASKS.values())
    inside = sorted((c for c in play if c not in targets), key=short_name)
    outside = sorted((p for p in permutations(SUBTASKS, 4) if p not in play), key=short_name)
    return inside, outside


def _take(pool: list, k: int, seed: int, performable: Callable[[tuple[str, ...]], bool], skip: set) -> list:
    order = np.random.default_rng([int(seed), TAG]).permutation(len(pool))
    out = []
    for i in order:
        seq = pool[int(i)]
        if seq in skip:
            continue
        if performable(seq):
            out.append(seq)
            if len(out) == k:
                return out
    raise UserError(f"only {len(out)} of {k} held-out sequences could be drawn (the expert performs too few): "
                    "lower paper.heldout.count")


def draw(play_chains, count: int, seed: int, performable: Callable[[tuple[str, ...]], bool],
         exclude: Iterable[tuple[str, ...]] = ()) -> dict[str, list[tuple[str, ...]]]:
    """``{"in_play": [...], "not_in_play": [...]}``: ``count // 2`` and ``count - count // 2`` sequences."""
    if int(count) < 2:
        raise UserError(f"paper.heldout.count={count}: give at least 2 (half in play, half not), or 0 for none")
    inside, outside = candidates(play_chains)
    skip = {tuple(e) for e in exclude}
    k_in = int(count) // 2
    return {"in_play": _take(inside, k_in, seed, performable, skip),
            "not_in_play": _take(outside, int(count) - k_in, seed, performable, skip)}


def draw_both(play_chains, count: int, test_seed: int, dev_seed: int, performable,
              exclude: Iterable[tuple[str, ...]] = ()) -> dict[str, dict[str, list[tuple[str, ...]]]]:
    """Both protocols' draws, disjoint: the test draw first, then the development draw without it."""
    if int(test_seed) == int(dev_seed):
        raise UserError(f"paper.heldout.test_seed and dev_seed are both {test_seed}: give them different seeds")
    exclude = list(exclude)
    test = draw(play_chains, count, test_seed, performable, exclude)
    dev = draw(play_chains, count, dev_seed, performable, [*exclude, *test["in_play"], *test["not_in_play"]])
    return {"test": test, "development": dev}
