"""The two protocols: which target demos a fine-tuning reads and which episodes an evaluation plays.

- ``development``: the demos and episodes every choice is made on: the dataset's ``targets-<task>``
  split (the expert's custom-target stream for other sequences) and the evaluation or development
  episode streams (``evaluate.stream``).
- ``test``: demos and episodes that no choice has seen, read only by ``make paper``'s final
  tables. Their seeds are drawn from streams of their own: ``protocol_seed`` hashes a tag, the
  protocol's base (``test_seed``), the sequence and an index into [2^62, 2^63), apart from every
  seed of the layout ``data.generation.episode_seed`` (< 10^10), so no test demo or episode
  shares a seed with play, targets, the evaluation stream or the development stream. The
  dataset's seed is not among them: a given sequence and index get the same seeds in every world
  (which sequences are drawn can differ between worlds: ``paper.heldout``).

A run of ``make paper`` is (pretraining seed, demo, fine-tuning seed): ``demo_index`` picks its
demo, ``evaluate.seed`` its episodes. Everything here is pure.
"""

from __future__ import annotations

import hashlib

from lit_switch.errors import UserError

PROTOCOLS = ("development", "test")
TEST_DEMO, TEST_EPISODE = "test-demo", "test-episode"
BASE = 2**62
TEST_ATTEMPTS = 50  # expert attempts per test demo before the sequence is declared not performable


def protocol_seed(tag: str, *parts) -> int:
    """An episode seed in [2^62, 2^63) from ``tag`` and ``parts`` (ints or strings).

    >>> 2**62 <= protocol_seed("test-demo", 0, "MW-K-BB-HC", 0, 0) < 2**63
    True
    """
    blob = "/".join([tag, *(str(p) for p in parts)]).encode()
    return BASE + int.from_bytes(hashlib.sha256(blob).digest()[:8], "big") % BASE


def heldout_demo_seeds(test_seed: int, sequence: str, index: int) -> list[int]:
    """The expert's attempt seeds for test demo ``index`` of ``sequence`` (its first success is the demo)."""
    return [protocol_seed(TEST_DEMO, test_seed, sequence, index, a) for a in range(TEST_ATTEMPTS)]


def heldout_episode_seeds(test_seed: int, sequence: str, group: int, n: int) -> list[int]:
    """The reset seeds of ``n`` test episodes of ``sequence``, episode group ``group`` (a run's ``evaluate.seed``)."""
    return [protocol_seed(TEST_EPISODE, test_seed, sequence, group, i) for i in range(int(n))]


def check_protocol(name: str, demo_index: int) -> None:
    """UserError for an unknown protocol or a negative demo index."""
    if str(name) not in PROTOCOLS:
        raise UserError(f"protocol={name!r}: use one of {', '.join(PROTOCOLS)} (test: the held-out demos and episodes "
                        "of make paper's final tables)")
    if int(demo_index) < 0:
        raise UserError(f"demo_index={demo_index}: give 0 or more (the fine-tuning reads demos[demo_index : demo_index + demos])")
