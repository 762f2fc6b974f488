"""``lit-switch data recrop SRC out=DIR data.crop...``: the same recorded demos, other crop windows.

The subtask-local split is derived from the play demos; recording them is what costs (about
15 minutes of both cores for the default preset). A recrop copies a generated folder's play
and target splits and cuts ``subtask_local`` again with ``crop`` (fitted with another
``coverage`` / ``lead``, or Table 6), under a spec and fingerprint of its own, so a model
trained on it names exactly what it saw. Written like ``data generate``: in a temporary folder
beside ``out``, moved into place at the end (``data.derived.write_derived``).
"""

from __future__ import annotations

import time
from pathlib import Path

from lit_switch.data.crop import subtask_local
from lit_switch.data.derived import write_derived
from lit_switch.data.store import MANIFEST, fingerprint, load_split, read_manifest
from lit_switch.errors import UserError

SPLIT = "subtask_local"


def recrop_dataset(src: Path, out: Path, crop: dict) -> tuple[Path, bool]:
    """Write ``out``: ``src`` with its subtask_local split cut with ``crop``; (out, False) if
    ``out`` already holds exactly that."""
    from lit_switch.data.generation import crop_windows

    src, out = Path(src).resolve(), Path(out).resolve()
    man = read_manifest(src)
    if man is None:
        raise UserError(f"{src} is not a generated dataset (no {MANIFEST}): recrop needs a folder from `lit-switch data generate`")
    spec = {**man["spec"], "crop": dict(crop)}
    fp = fingerprint(spec)
    if out.exists():
        have = read_manifest(out) if out.is_dir() else None
        if have is not None and have.get("fingerprint") == fp:
            return out, False
        raise UserError(f"out={out} exists and holds another dataset: choose another out=... or delete it")
    t0 = time.time()
    play = load_split(src, "play")
    windows, fitted_on = crop_windows(play, crop)
    crops = subtask_local(play, str(src), windows=windows)
    write_derived(src, out, man, spec, {SPLIT: crops}, f"recropped from {src.name}", manifest={
        "crop": {**crop, "table": {s: list(w) for s, w in windows.items()}, "fitted_on": fitted_on},
        "recropped_from": {"path": str(src), "fingerprint": man["fingerprint"]},
        "seconds": round(time.time() - t0, 1),
        "splits": {**man["splits"], SPLIT: {**man["splits"][SPLIT], "episodes": len(crops),
                                            "steps": int(sum(len(c) for c in crops))}}})
    return out, True
