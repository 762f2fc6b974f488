"""State normalisation: per-dimension mean and std of the training states, computed once.

The statistics come from the train split of the offline data only (never the validation
episodes, never the target demos) and travel with every model as buffers, so a registered
module normalises raw states on its own.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lit_switch.errors import UserError

MIN_STD = 1e-2  # floor on std: a dimension constant in the data (an object never moved)
                # would otherwise blow up to 1e6 the first time it moves at test time


@dataclass
class Normalizer:
    mean: np.ndarray  # (d,) float32
    std: np.ndarray   # (d,) float32, >= min_std

    @classmethod
    def fit(cls, states: np.ndarray, min_std: float = MIN_STD) -> Normalizer:
        """From states (N, d); std floored at min_std."""
        if states.ndim != 2 or len(states) == 0:
            raise UserError(f"cannot fit a normaliser on states of shape {states.shape}: need (N, d) with N > 0")
        if min_std <= 0:
            raise UserError(f"min_std={min_std} must be > 0: use e.g. {MIN_STD}")
        mean = states.mean(0, dtype=np.float64)
        std = np.maximum(states.std(0, dtype=np.float64), min_std)
        return cls(mean=mean.astype(np.float32), std=std.astype(np.float32))

    @classmethod
    def identity(cls, dim: int) -> Normalizer:
        return cls(mean=np.zeros(dim, np.float32), std=np.ones(dim, np.float32))

    @property
    def dim(self) -> int:
        return len(self.mean)

    def normalize(self, states: np.ndarray) -> np.ndarray:
        """(.., d) raw -> (.., d) normalised."""
        return ((states - self.mean) / self.std).astype(np.float32)

    def denormalize(self, states: np.ndarray) -> np.ndarray:
        return (states * self.std + self.mean).astype(np.float32)

    def to_dict(self) -> dict[str, list[float]]:
        """Plain lists (JSON/YAML-safe)."""
        return {"mean": self.mean.tolist(), "std": self.std.tolist()}

    @classmethod
    def from_dict(cls, d: dict) -> Normalizer:
        try:
            mean = np.asarray(d["mean"], np.float32)
            std = np.asarray(d["std"], np.float32)
        except KeyError as e:
            raise UserError(f"normaliser dict lacks {e.args[0]!r}: expected keys 'mean' and 'std'") from None
        if mean.shape != std.shape or mean.ndim != 1:
            raise UserError(f"normaliser mean {mean.shape} and std {std.shape} must be equal 1-d shapes")
        return cls(mean=mean, std=std)
