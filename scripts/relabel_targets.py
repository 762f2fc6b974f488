"""A copy of a generated dataset whose target demos carry the expert's intended labels, same states.

Every ``targets-<task>`` split is re-recorded from its demos' own seeds with the dataset's target
style and ``labels=intended`` (the expert's action before its noise, as play's labels); the states
must come out equal to the stored ones, else the expert changed since the dataset was made (a
one-line error, nothing written). The copy is what ``lit-switch data generate
data.targets.labels=intended`` writes from the same config (its manifest carries that style and
fingerprint), without recording the play demos again. Custom orders (``targets-cache``) are not
copied: finetune and probe record them on demand with the copy's style, from the same seeds.
A diagnostic of docs/notes/closed-loop.md section 8 (the bottom-burner knob), not a default.

    .venv/bin/python scripts/relabel_targets.py data/default /tmp/intended
    lit-switch finetune task=task1 out=/tmp/intended 'finetune.components=[gcbc]' finetune.evaluate=false

Prints one line per split and as its last line a JSON object.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from lit_switch.data.derived import write_derived
from lit_switch.data.generation import record_to_trajectory
from lit_switch.data.store import MANIFEST, load_split, read_manifest
from lit_switch.data.targets import CACHE_DIR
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
    arm_std, target_style = float(spec["reset"]["arm_std"]), Style(**style)
    summary, splits = {}, {}
    for split in sorted(s for s in man["splits"] if s.startswith("targets-")):
        old = load_split(src, split)
        new = []
        for tr in old:
            rec = recorder(tr.tasks, int(tr.meta["seed"]), max_steps=int(tr.meta["recorded_steps"]),
                           arm_std=arm_std, style=target_style)
            nt = record_to_trajectory(rec, "targets")
            if not np.array_equal(nt.observations, tr.observations):  # shapes included
                raise UserError(f"{split} demo seed {tr.meta['seed']} records other states than {src} holds: "
                                "the expert changed since the dataset was made; regenerate it with "
                                "`lit-switch data generate data.targets.labels=intended`")
            nt.meta = dict(tr.meta)
            new.append(nt)
        diff = np.concatenate([np.abs(n.actions - o.actions)[:, :7] for n, o in zip(new, old, strict=True)])
        summary[split] = {"demos": len(new), "arm_label_change_mean": round(float(diff.mean()), 4)}
        print(f"{split}: {len(new)} demos relabelled, mean |intended - executed| on the arm "
              f"{summary[split]['arm_label_change_mean']}", flush=True)
        splits[split] = new
    spec = {**spec, "style": {**(spec.get("style") or {"play": None}), "targets": style}}
    write_derived(src, dst, man, spec, splits, f"intended labels (relabelled from {src.name})", skip=(CACHE_DIR,))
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
