"""The runs of a cell: (pretraining seed, demo, fine-tuning seed), each scored on its own episodes.

``make paper`` fills every cell of Tables 2-5 and of the held-out sequences with ``paper.runs``
runs spread over ``paper.pretrainings`` pretrainings: run r fine-tunes on its own demo
(``demo_index`` r of the protocol), with its own fine-tuning seed, from pretraining r mod P, and
is scored on its own ``paper.episodes`` episodes (episode group ``evaluate.seed`` r). Every seed
comes from the base ``paper.seed``, apart from ``seed``, which fixes the dataset: a rerun with
another base reads the same world with other pretrainings and fine-tuning seeds, and on the test
protocol other demos and episodes too (``test_seed`` = the base). A development-protocol job of
another base reads the same development demos and episodes (the dataset's split and streams).

Pretraining k of base b is seeded ``seed + 1000 b + k``, except base 0's first: the
``@pretrained`` versions ``make pretrain`` registers (fitted with ``seed``; ``pretrain_seed``
None). Every other one is a pretraining job of the plan, registered under ``@pretrained-p<N>``. Pure.
"""

from __future__ import annotations

from dataclasses import dataclass

from lit_switch.errors import UserError

BASE_STRIDE = 1000  # seeds of base b: 1000 b + index (fewer than 1000 runs or pretrainings per base)


@dataclass(frozen=True)
class Run:
    """One run: its index in the cell, pretraining seed, demo index, fine-tuning seed, episode group."""

    index: int
    pretrain_seed: int | None  # None: the default @pretrained versions
    demo_index: int
    finetune_seed: int
    episode_group: int

    def overrides(self, protocol: str, base: int, episodes: int) -> tuple[str, ...]:
        """The job overrides of this run on ``protocol`` (test: the held-out demos and episodes of ``base``)."""
        out = [f"protocol={protocol}", f"demo_index={self.demo_index}", f"seed={self.finetune_seed}",
               f"pretrain_seed={'null' if self.pretrain_seed is None else self.pretrain_seed}",
               f"evaluate.seed={self.episode_group}", f"seeds={int(episodes)}"]
        if protocol == "test":
            out.append(f"test_seed={int(base)}")
        else:
            out.append("evaluate.stream=development")
        return tuple(out)


def pretrain_seeds(data_seed: int, base: int, pretrainings: int) -> list[int | None]:
    """The P pretraining seeds of ``base`` (None: the default pretraining, base 0's first)."""
    seeds = [int(data_seed) + BASE_STRIDE * int(base) + k for k in range(int(pretrainings))]
    return [None if (int(base), k) == (0, 0) else s for k, s in enumerate(seeds)]


def runs(data_seed: int, base: int, n: int, pretrainings: int) -> list[Run]:
    """The ``n`` runs of a cell under ``base``, run r on pretraining r mod ``pretrainings``."""
    check_grid(n, pretrainings)
    ps = pretrain_seeds(data_seed, base, pretrainings)
    off = BASE_STRIDE * int(base)
    return [Run(r, ps[r % len(ps)], r, off + r, r) for r in range(int(n))]


def check_grid(n: int, pretrainings: int) -> None:
    """UserError for an empty grid or more pretrainings than runs (a pretraining no run uses)."""
    if int(n) < 1:
        raise UserError(f"paper.runs={n}: give at least 1 run per cell (the default preset: 5)")
    if not 1 <= int(pretrainings) <= int(n):
        raise UserError(f"paper.pretrainings={pretrainings}: give 1..paper.runs ({n}); each pretraining needs a run")
    if max(int(n), int(pretrainings)) >= BASE_STRIDE:
        raise UserError(f"paper.runs={n}: at most {BASE_STRIDE - 1} runs per cell")
