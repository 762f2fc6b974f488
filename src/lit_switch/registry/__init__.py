"""MLflow: log, register, alias, load, pull."""
