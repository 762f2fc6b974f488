"""``lit-switch data stats PATH [--json]``: per-split statistics of any readable dataset."""

from __future__ import annotations

import json

from lit_switch.data.crop import coverage_report, subtask_local
from lit_switch.data.stats import crop_stats, split_stats
from lit_switch.data.store import available_splits, crop_windows, is_generated, load_split


def dataset_stats(path: str) -> dict:
    """{split: statistics} for every split of ``path`` (subtask_local gains its crop figures).

    For a D4RL or Minari file the crops are cut from the play demos read once, and a file in
    which no demo completes a subtask (random play) is described with 0 crops; only training
    refuses it (``load_split(..., "subtask_local")``).
    """
    out = {}
    cache = {}
    generated = is_generated(path)
    for split in available_splits(path):
        if split == "subtask_local" and not generated and "play" in cache:
            trajs = subtask_local(cache["play"], str(path), allow_empty=True)
        else:
            trajs = load_split(path, split)
        cache[split] = trajs
        out[split] = split_stats(trajs)
        if split == "subtask_local" and "play" in cache:
            out[split].update(crop_stats(cache["play"], trajs))
            windows = crop_windows(path)
            out[split]["windows"] = {s: list(w) for s, w in windows.items()}
            out[split]["coverage"] = coverage_report(cache["play"], windows)
    return out


def _table(result: dict) -> str:
    rows = [f"{'split':<22}{'trajs':>7}{'steps':>9}{'mean len':>10}{'sets':>6}  subtask counts"]
    for split, s in result.items():
        counts = " ".join(f"{k.replace(' ', '_')}={v}" for k, v in s["subtask_counts"].items())
        rows.append(f"{split:<22}{s['trajectories']:>7}{s['steps']:>9}{s['mean_length']:>10.1f}"
                    f"{s['distinct_sets']:>6}  {counts}")
        if "crops" in s:
            rows.append(f"{'':<22}crops {s['crops']}, kept {s['kept_steps']} of {s['play_steps']} play steps "
                        f"({100 * s['removed_share']:.1f}% removed; {100 * s['uncovered_share']:.1f}% in no crop)")
            for sub, c in s.get("coverage", {}).items():
                if c["contact_inside"] is None or c["approach_inside"] is None:
                    continue
                rows.append(f"{'':<22}{sub:<14} window {tuple(c['window'])}: contact onset inside the crop in "
                            f"{100 * c['contact_inside']:.0f}% of {c['demos']} demos (median {c['contact_median']:+.0f} "
                            f"steps from the reward), approach start in {100 * c['approach_inside']:.0f}%")
    return "\n".join(rows)


def stats(path: str, as_json: bool = False) -> dict:
    """Print the table (and with ``as_json`` one JSON object as the last line); return the dict."""
    result = dataset_stats(path)
    print(_table(result))
    if as_json:
        print(json.dumps({"path": str(path), "splits": result}))
    return result
