"""lit-switch: one-shot imitation with skill chaining (FIST + GCBC policy switching)."""

__version__ = "0.1.0"
