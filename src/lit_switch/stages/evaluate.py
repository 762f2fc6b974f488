"""The evaluation stage: the evaluation callback alone, on the registered versions.

Under ``torchrun --nproc_per_node K`` (or any launcher that sets RANK / WORLD_SIZE /
MASTER_ADDR) each process joins a gloo process group and runs its shard of the episodes;
rank 0 gathers, prints the table and logs.
"""

from __future__ import annotations

import json
import os
import sys

from lit_switch.specs.stages import EvaluateSpec
from lit_switch.stages.trainer import set_threads

JSON_KEYS = ("success_rate", "success_ci95", "mean_reward", "reward_ci95", "ordered_success_rate", "mean_length",
             "skill_share", "switches", "chain")


def summary_json(result: dict) -> dict:
    """The last-line JSON of an evaluation result."""
    return {"task": result["task"], "seeds": result["seeds"], "run_id": result.get("run_id"),
            "alpha": {k: {"used": v["used"], "fixed": v["fixed"], "auto": v["auto"]} for k, v in result["alpha"].items()},
            "agents": {a: {k: m[k] for k in JSON_KEYS if k in m} for a, m in result["agents"].items()}}


def _init_distributed() -> bool:
    import torch.distributed as dist

    if int(os.environ.get("WORLD_SIZE", "1")) > 1 and not dist.is_initialized():
        dist.init_process_group("gloo")
        return True
    return False


def print_result(result: dict, as_json: bool = False) -> None:
    from lit_switch.evaluation.report import format_table

    print(format_table(result))
    print(f"logged to MLflow run {result['run_id']} ({result['wall_s']} s of episodes)", file=sys.stderr)
    if as_json:
        print(json.dumps(summary_json(result)))


def run_evaluation(spec: EvaluateSpec) -> dict | None:
    """Evaluate the spec's agents on its task; print the table and return the result on rank 0.

    The versions and the inputs are read once, here: the callback is handed them."""
    from lit_switch.evaluation.assemble import resolve_uris
    from lit_switch.evaluation.callback import EvaluationCallback
    from lit_switch.stages.inputs import read_inputs

    set_threads(spec.threads)
    started = _init_distributed()
    try:
        uris = resolve_uris(spec.evaluation.models, spec.evaluation.roles)  # missing models fail before any data is made
        inputs = read_inputs(spec.inputs)
        cb = EvaluationCallback(spec.evaluation, inputs.demos[0], inputs.offline,
                                demo_fingerprint=inputs.demo_fingerprint)
        result = cb.run(uris)
        if result is not None:
            print_result(result)
        return result
    finally:
        if started:
            import torch.distributed as dist

            dist.destroy_process_group()
