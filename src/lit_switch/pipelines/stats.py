"""``lit-switch data stats PATH [--json]``: per-split statistics of any readable dataset."""

from __future__ import annotations

import json

from lit_switch.data.crop import coverage_report, subtask_local
from lit_switch.data.realism import realism
from lit_switch.data.stats import crop_stats, split_stats
from lit_switch.data.store import (
    available_splits,
    crop_windows,
    is_generated,
    load_split,
    read_manifest,
)


def dataset_stats(path: str) -> tuple[dict, dict]:
    """({split: statistics}, {split: trajectories}) for every split of ``path`` (subtask_local gains
    its crop figures; the trajectories are read once, for the realism block too).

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
    return out, cache


def realism_of(path: str, cache: dict) -> dict | None:
    """The realism block (``data.realism``) of a dataset with a play split; None without one."""
    if "play" not in cache:
        return None
    targets = [t for name, trajs in cache.items() if name.startswith("targets") for t in trajs]
    man = read_manifest(path) if is_generated(path) else None
    return realism(cache["play"], targets, (man or {}).get("expert_bar"))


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


def _realism_rows(block: dict) -> str:
    rows = ["realism (docs/worlds.md): " + ", ".join(
        f"{k} {'met' if ok else 'missed' if ok is not None else 'n/a'}" for k, ok in block["checks"].items())]
    if block["table6_inside"]:
        worst = min(block["table6_inside"], key=block["table6_inside"].get)
        rows.append(f"  Table 6 windows hold onset and release in >= {100 * block['table6_inside'][worst]:.0f}% "
                    f"of demos (worst: {worst}); they remove {100 * block['removed_share']:.1f}% of play; "
                    f"mean play demo {block['mean_play_length']:.1f} steps")
    for key, shares in block["route_modes"].items():
        rows.append(f"  route modes of {key}: " + " / ".join(f"{100 * s:.0f}%" for s in shares))
    return "\n".join(rows)


def stats(path: str, as_json: bool = False, routes_figure: str | None = None) -> dict:
    """Print the table and the realism block (and with ``as_json`` one JSON object as the last
    line); with ``routes_figure`` draw the route modes' paths to that PNG; return the dict."""
    result, cache = dataset_stats(path)
    block = realism_of(path, cache)
    print(_table(result))
    if block is not None:
        print(_realism_rows(block))
    if routes_figure and "play" in cache:
        from lit_switch.data.route_figure import draw_routes

        print(f"route paths drawn to {draw_routes(cache['play'], routes_figure)}")
    if as_json:
        print(json.dumps({"path": str(path), "splits": result, "realism": block}))
    return {"splits": result, "realism": block}
