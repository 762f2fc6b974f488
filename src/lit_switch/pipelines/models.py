"""``lit-switch models list``: the registered versions, as a table or one JSON line."""

from __future__ import annotations

import json

from lit_switch.config import load_config
from lit_switch.registry.listing import list_versions

KEYS = ("component", "name", "version", "aliases", "uri")


def list_models(as_json: bool = False) -> list[dict]:
    """Print every registered version; with ``as_json`` the last line is a JSON list of {KEYS}."""
    cfg = load_config()
    rows = [{k: r[k] for k in KEYS} for r in list_versions(cfg, tuple(cfg.components))]
    if as_json:
        print(json.dumps(rows))
        return rows
    if not rows:
        print("no registered models: run `lit-switch pretrain` (make pretrain)")
        return rows
    table = [("component", "name", "version", "aliases", "uri")]
    table += [(r["component"], r["name"], str(r["version"]), ",".join(r["aliases"]) or "-", r["uri"]) for r in rows]
    widths = [max(len(row[i]) for row in table) for i in range(len(KEYS))]
    for row in table:
        print("  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip())
    return rows
