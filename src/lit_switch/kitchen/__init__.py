"""The world: env factory, subtask and target-task definitions, the scripted expert."""
