"""``lit-switch probe``: the probe stage (``stages.probe``) on the spec the command line resolved;
with ``--json`` its summary as the last line."""

from __future__ import annotations

import json

from lit_switch.specs.stages import ProbeSpec
from lit_switch.stages.probe import run_probe_stage, summary_json


def probe(spec: ProbeSpec, as_json: bool = False) -> dict:
    result = run_probe_stage(spec)
    if as_json:
        print(json.dumps(summary_json(result)))
    return result
