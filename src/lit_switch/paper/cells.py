"""One table cell from the evaluations of one configuration over fine-tuning seeds.

With one seed the cell is that evaluation: success rate with its 95% Wilson interval and mean
reward. With several, the episodes are pooled (interval over all of them) and the spread of the
per-seed success rates is reported beside it (the paper preset's "20 seeds" over fine-tunings).
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass

from lit_switch.evaluation.metrics import wilson


@dataclass
class Cell:
    success: float        # pooled success rate
    ci: tuple[float, float]
    reward: float         # mean reward (0-4) over all episodes
    episodes: int
    seeds: int
    seed_sd: float | None  # sd of the per-seed success rates (None with one seed)
    runs: list[str]

    def text(self) -> str:
        sd = f" ±{100 * self.seed_sd:.0f} sd" if self.seed_sd is not None else ""
        return (f"{100 * self.success:.0f}% [{100 * self.ci[0]:.0f}, {100 * self.ci[1]:.0f}]{sd} "
                f"({self.reward:.2f})")


def cell(records, agent: str) -> Cell | None:
    """The cell of ``agent`` over ``records`` (one per fine-tuning seed); None if none holds it."""
    eps, rates, runs = [], [], []
    for r in records:
        mine = (r.episodes or {}).get(agent)
        if not mine:
            continue
        eps += mine
        rates.append(sum(e["success"] for e in mine) / len(mine))
        runs.append(r.run_id)
    if not eps:
        return None
    k, n = sum(bool(e["success"]) for e in eps), len(eps)
    return Cell(k / n, wilson(k, n), sum(e["reward"] for e in eps) / n, n, len(rates),
                statistics.pstdev(rates) if len(rates) > 1 else None, runs)


def paper_text(ref: dict, agent_or_key, task: str) -> str:
    got = ref.get(agent_or_key, {}).get(task)
    return "–" if got is None else f"{got[0]:.0f}% ({got[1]:.2f})"
