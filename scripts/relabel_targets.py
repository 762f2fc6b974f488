"""A copy of a generated dataset whose target demos carry the expert's intended labels, same states.

Every ``targets-<task>`` split is re-recorded from its demos' own seeds with the dataset's target
style and ``labels=intended`` (the expert's action before its noise, as play's labels); the states
must come out equal to the stored ones, else the expert changed since the dataset was made (a
one-line error, nothing written). The copy is what ``lit-switch data generate
data.targets.labels=intended`` writes from the same config (its manifest carries that style and
fingerprint), without recording the play demos again. Custom orders (``targets-cache``) are not
copied: finetune and probe record them on demand with the copy's style, from the same seeds.
A diagnostic of docs/closed-loop.md section 8 (the bottom-burner knob), not a default.

    .venv/bin/python scripts/relabel_targets.py data/default /tmp/intended
    lit-switch finetune task=task1 out=/tmp/intended 'finetune.components=[gcbc]' finetune.evaluate=false

Prints one line per split and as its last line a JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

from lit_switch.data.generation import config_fingerprint, record_to_trajectory
from lit_switch.data.minari_io import dataset_id, write_minari
from lit_switch.data.store import MANIFEST, fingerprint, load_split, read_manifest, save_cache
from lit_switch.errors import UserError


def relabel_dataset(src: Path, dst: Path, recorder=None) -> dict:
    """Write the relabelled copy of ``src`` to ``dst`` (see the module docstring); a summary dict."""
    from lit_switch.kitchen.expert.style import Style

    man = read_manifest(src)
    if man is None:
        raise UserError(f"{src} is not a generated dataset (no {MANIFEST}): give the folder `lit-switch data generate` wrote")
    if dst.exists():
        raise UserError(f"{dst} exists: give a new folder for the relabelled copy")
    spec = man["spec"]
    style = dict((spec.get("style") or {}).get("targets") or Style().to_dict())  # none recorded: the recorder's default
    if style.get("labels") == "intended":
        raise UserError(f"{src}'s target demos already carry intended labels: nothing to relabel")
    style["labels"] = "intended"
    if recorder is None:
        from lit_switch.kitchen.expert import record_episode as recorder
    arm_std = float(spec["reset"]["arm_std"])
    dst.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{dst.name}.partial-", dir=dst.parent))
    summary = {}
    try:
        shutil.copytree(src, tmp, dirs_exist_ok=True, ignore=shutil.ignore_patterns("targets-cache", ".*"))
        for split in sorted(s for s in man["splits"] if s.startswith("targets-")):
            old = load_split(src, split)
            new = []
            for tr in old:
                rec = recorder(tr.tasks, int(tr.meta["seed"]), max_steps=int(tr.meta["recorded_steps"]),
                               arm_std=arm_std, style=Style(**style))
                nt = record_to_trajectory(rec, "targets")
                if nt.observations.shape != tr.observations.shape or not np.array_equal(nt.observations, tr.observations):
                    raise UserError(f"{split} demo seed {tr.meta['seed']} records other states than {src} holds: "
                                    "the expert changed since the dataset was made; regenerate it with "
                                    "`lit-switch data generate data.targets.labels=intended`")
                nt.meta = dict(tr.meta)
                new.append(nt)
            diff = np.concatenate([np.abs(n.actions - o.actions)[:, :7] for n, o in zip(new, old, strict=True)])
            summary[split] = {"demos": len(new), "arm_label_change_mean": round(float(diff.mean()), 4)}
            print(f"{split}: {len(new)} demos relabelled, mean |intended - executed| on the arm "
                  f"{summary[split]['arm_label_change_mean']}", flush=True)
            save_cache(new, tmp / man["splits"][split]["cache"])
            shutil.rmtree(tmp / dataset_id(split), ignore_errors=True)
            write_minari(new, tmp, split, f"lit-switch {split} split, intended labels (relabelled from {src.name})")
        spec = {**spec, "style": {**(spec.get("style") or {"play": None}), "targets": style}}
        man = {**man, "spec": spec, "fingerprint": fingerprint(spec), "config_fingerprint": config_fingerprint(spec)}
        (tmp / MANIFEST).write_text(json.dumps(man, indent=1))
        os.replace(tmp, dst)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return summary


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("src", type=Path, help="a generated dataset folder (data/default)")
    ap.add_argument("dst", type=Path, help="a new folder for the relabelled copy")
    args = ap.parse_args()
    try:
        summary = relabel_dataset(args.src.expanduser().resolve(), args.dst.expanduser().resolve())
    except UserError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(json.dumps({"name": "relabel_targets", "src": str(args.src), "dst": str(args.dst), "splits": summary}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
