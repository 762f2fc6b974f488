"""``lit-switch paper shard=I/N``: which machine runs which job.

A job belongs to shard ``1 + sha256(name) mod N``: every machine computes the same split from the
plan alone, without talking to the others, and a job's shard does not depend on results (the
look-up jobs' overrides name the best Switch variant, known only once the main tables are done;
their names do not) or on the world (a shard that started before the data changed still agrees
with the others). A shard waits for the jobs of other shards that its own need (``jobs.link``):
a pretraining belongs to exactly one shard, so two machines never register it twice.
"""

from __future__ import annotations

import hashlib
import re

from lit_switch.errors import UserError


def parse_shard(value) -> tuple[int, int] | None:
    """``"2/3"`` -> (2, 3); None for no sharding; UserError for anything else."""
    if value is None:
        return None
    m = re.fullmatch(r"\s*(\d+)\s*/\s*(\d+)\s*", str(value))
    if m is None or not 1 <= int(m[1]) <= int(m[2]):
        raise UserError(f"shard={value}: write shard=I/N with 1 <= I <= N (shard=1/2 on one machine, shard=2/2 on the other)")
    return int(m[1]), int(m[2])


def shard_of(name: str, n: int) -> int:
    """The shard (1..n) of the job named ``name``."""
    return 1 + int(hashlib.sha256(name.encode()).hexdigest()[:12], 16) % n


def in_shard(name: str, shard: tuple[int, int] | None) -> bool:
    return shard is None or shard_of(name, shard[1]) == shard[0]
