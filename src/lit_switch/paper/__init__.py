"""``lit-switch paper``: the paper's experiments as jobs, run or reused, and written up.

jobs (what to run, and what each needs) -> checks (the plan against the data) -> cluster (each job
a Ray task, in dependency order, on one machine or many) -> runner (fine-tune /
evaluate / pretrain through the stage functions the pipelines hand in, or reuse a finished
MLflow run) -> cells (aggregate over fine-tuning seeds) -> tables, zones, figures -> report.
"""
