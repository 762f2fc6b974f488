"""``lit-switch models list``: the registered versions, as a table or one JSON line."""

from __future__ import annotations

import json

from lit_switch.config import load_config
from lit_switch.registry.listing import list_versions

KEYS = ("component", "name", "version", "aliases", "preset", "finetuned_from", "uri")


def _table(rows: list[tuple[str, ...]]) -> None:
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    for row in rows:
        print("  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip())


def list_models(as_json: bool = False) -> list[dict]:
    """Print every registered version: its aliases, preset and what it was fine-tuned from.

    With ``as_json`` the last line is a JSON list of {KEYS} (``preset`` / ``finetuned_from`` null where unknown).
    """
    cfg = load_config()
    rows = [{k: r[k] for k in KEYS} for r in list_versions(cfg, tuple(cfg.components))]
    if as_json:
        print(json.dumps(rows))
        return rows
    if not rows:
        print("no registered models: run `lit-switch pretrain` (make pretrain)")
        return rows
    _table([KEYS] + [(r["component"], r["name"], str(r["version"]), ",".join(r["aliases"]) or "-",
                      r["preset"] or "-", r["finetuned_from"] or "-", r["uri"]) for r in rows])
    return rows
