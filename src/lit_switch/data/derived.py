"""A generated dataset derived from another: some splits replaced, a spec of its own.

``data recrop`` (another subtask-local cut) and ``scripts/relabel_targets.py`` (other target
labels) keep the recorded demos they do not change and write the ones they do; both go through
``write_derived``: built in a hidden temporary folder beside ``out`` and moved into place with
one ``os.replace``, the manifest written last, so a failure leaves nothing behind.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

from lit_switch.data.minari_io import dataset_id, write_minari
from lit_switch.data.store import MANIFEST, fingerprint, save_cache
from lit_switch.data.trajectory import Trajectory


def write_derived(src: Path, out: Path, man: dict, spec: dict, splits: dict[str, list[Trajectory]], note: str,
                  manifest: dict | None = None, skip: tuple[str, ...] = ()) -> None:
    """Write ``out``: the generated folder ``src`` (manifest ``man``) with ``splits`` replaced
    (Minari and npz cache, described as ``note``), every other file copied but the paths in
    ``skip``, and ``man`` under ``spec``'s fingerprints updated with ``manifest``."""
    from lit_switch.data.generation import config_fingerprint

    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    try:
        drop = {MANIFEST, *skip, *(f"cache/{n}.npz" for n in splits), *(dataset_id(n) for n in splits)}
        for item in src.rglob("*"):
            rel = item.relative_to(src).as_posix()
            if any(rel == s or rel.startswith(s + "/") for s in drop) or item.is_dir():
                continue
            dst = tmp / rel
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(item, dst)
        (tmp / "cache").mkdir(exist_ok=True)
        for name, trajs in splits.items():
            write_minari(trajs, tmp, name, f"lit-switch {name} split, {note}")
            save_cache(trajs, tmp / "cache" / f"{name}.npz")
        new = {**man, "fingerprint": fingerprint(spec), "config_fingerprint": config_fingerprint(spec), "spec": spec,
               **(manifest or {})}
        (tmp / MANIFEST).write_text(json.dumps(new, indent=1))
        os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
