"""``lit-switch evaluate``: the evaluation stage (``stages.evaluate``) on the spec the command line resolved.

Prints the table and, with ``--json``, as the last line one JSON object ``{"task", "seeds", "agents": {...}}``.
"""

from __future__ import annotations

import json

from lit_switch.specs.stages import EvaluateSpec
from lit_switch.stages.evaluate import run_evaluation, summary_json


def evaluate(spec: EvaluateSpec, as_json: bool = False) -> dict | None:
    """Evaluate ``spec.evaluation.agents`` on its task; return the result on rank 0."""
    result = run_evaluation(spec)
    if result is not None and as_json:
        print(json.dumps(summary_json(result)))
    return result
