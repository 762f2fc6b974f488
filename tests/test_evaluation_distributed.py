"""Episodes sharded over torch.distributed ranks and gathered on rank 0 (2 gloo processes)."""

from __future__ import annotations

import socket

import torch.distributed as dist
import torch.multiprocessing as mp


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _rank(rank: int, world: int, port: int, out) -> None:
    from lit_switch.evaluation.callback import dist_info, eval_seeds, gather_to_rank0, rank_share

    dist.init_process_group("gloo", init_method=f"tcp://127.0.0.1:{port}", rank=rank, world_size=world)
    try:
        r, w = dist_info()
        seeds = eval_seeds(0, 5)
        mine = rank_share(seeds, 2, r, w)                     # the callback's sharding: blocks of 2
        got = gather_to_rank0({"gcbc": [{"seed": s, "rank": r} for s in mine]}, r, w)
        out.put((r, got))
    finally:
        dist.destroy_process_group()


def test_shards_cover_every_seed_once_and_rank0_gathers():
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    port = _free_port()
    procs = [ctx.Process(target=_rank, args=(r, 2, port, q)) for r in range(2)]
    for p in procs:
        p.start()
    res = dict(q.get(timeout=60) for _ in procs)
    for p in procs:
        p.join(timeout=30)
    assert res[1] is None
    parts = res[0]
    from lit_switch.evaluation.callback import eval_seeds

    seeds = [e["seed"] for p in parts for e in p["gcbc"]]
    assert sorted(seeds) == sorted(eval_seeds(0, 5)) and len(set(seeds)) == 5
    assert [e["rank"] for e in parts[1]["gcbc"]] == [1, 1]
    assert [e["seed"] for e in parts[0]["gcbc"]] == [eval_seeds(0, 5)[i] for i in (0, 1, 4)]  # blocks 0 and 2


def test_rank_shares_are_whole_blocks_in_order():
    """Each rank plays whole blocks, so a block is the same batch at any world size."""
    from lit_switch.evaluation.callback import rank_share

    seeds = list(range(23))
    assert rank_share(seeds, 10, 0, 1) == seeds
    assert rank_share(seeds, 10, 0, 2) == [*range(10), 20, 21, 22] and rank_share(seeds, 10, 1, 2) == list(range(10, 20))
    assert rank_share(seeds, 10, 3, 4) == []
