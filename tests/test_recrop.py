"""``data recrop`` on the fake dataset: play and targets copied as they are, subtask_local cut again
under a spec of its own; the same call again writes nothing."""

from __future__ import annotations

import numpy as np

from lit_switch.data.recrop import recrop_dataset
from lit_switch.data.store import load_split, read_manifest


def test_recrop_keeps_the_demos_and_cuts_subtask_local_again(fake_dataset, tmp_path):
    out, made = recrop_dataset(fake_dataset, tmp_path / "t6", {"windows": "table6"})
    assert made and not recrop_dataset(fake_dataset, out, {"windows": "table6"})[1]
    man, src = read_manifest(out), read_manifest(fake_dataset)
    assert man["spec"]["crop"] == {"windows": "table6"} and man["fingerprint"] != src["fingerprint"]
    assert man["recropped_from"]["fingerprint"] == src["fingerprint"]
    for split in ("play", "targets-task1"):
        assert all(np.array_equal(a.actions, b.actions)
                   for a, b in zip(load_split(fake_dataset, split), load_split(out, split), strict=True))
    crops = load_split(out, "subtask_local")
    assert man["splits"]["subtask_local"]["episodes"] == len(crops) > 0
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == []   # no partial folder left
    assert not list(tmp_path.glob(".t6.partial-*"))
