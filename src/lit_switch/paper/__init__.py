"""``lit-switch paper``: the paper's experiments as jobs, run or reused, and written up.

jobs (what to run, and what each needs) -> checks (the plan against the data) -> shards (which
machine runs which) -> schedule (in dependency order, in N processes) -> runner (fine-tune /
evaluate / pretrain through the stage functions the pipelines hand in, or reuse a finished
MLflow run) -> cells (aggregate over fine-tuning seeds) -> tables, zones, figures -> report.
"""
