"""Evaluation: env batches, rollouts, metrics with intervals, the evaluation Callback, reports."""
