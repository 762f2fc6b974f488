"""``lit-switch models list | promote | pull``: what the registry holds, moving aliases, copying a version out."""

from __future__ import annotations

import json
import sys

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


def promote_model(name: str, version: str, alias: str) -> dict:
    """Move ``alias`` of ``name`` (``gcbc`` or ``lit-switch-gcbc``) to ``version``; print what moved."""
    from lit_switch.registry.promote import promote

    out = promote(load_config(), name, version, alias)
    was = "was unset" if out["previous"] is None else f"was version {out['previous']}"
    print(f"{out['name']} @{out['alias']} -> version {out['version']} ({was})")
    return out


def pull_model(spec: str, dst: str, as_json: bool = False) -> dict:
    """Write ``spec`` (``gcbc@pretrained``, ``gcbc/3``) to folder ``dst``; print where (JSON last with ``as_json``)."""
    from lit_switch.registry.pull import pull_to_folder

    info = pull_to_folder(load_config(), spec, dst)
    print(f"pulled {info['name']} version {info['version']} ({info['component']}) to {dst}", file=sys.stderr)
    if as_json:
        print(json.dumps(info))
    return info
