"""``lit-switch paper``: the paper's experiments as jobs, run or reused, and written up.

jobs (what to run) -> runner (fine-tune / evaluate, or reuse a finished MLflow run) ->
cells (aggregate over fine-tuning seeds) -> tables, zones, figures -> report (docs/results.md).
"""
