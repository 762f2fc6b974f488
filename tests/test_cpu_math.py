"""``stages.trainer.set_threads``: the process's CPU math settings from ``trainer.*``."""

from __future__ import annotations

import torch

from lit_switch.config import load_config
from lit_switch.stages.resolve import threads_of
from lit_switch.stages.trainer import set_threads

DENORMAL = 1e-39  # below float32's smallest normal number, 1.18e-38


def test_flush_denormal_makes_denormals_zero_and_false_keeps_them():
    threads = torch.get_num_threads()
    try:
        set_threads(threads_of(load_config(["trainer.flush_denormal=true", "trainer.num_threads=1"])))
        assert torch.get_num_threads() == 1
        assert (torch.tensor([DENORMAL]) * 2).item() == 0.0
        set_threads(threads_of(load_config(["trainer.flush_denormal=false"])))
        assert (torch.tensor([DENORMAL]) * 2).item() > 0.0
        assert load_config().trainer.flush_denormal is True      # on by default (docs/benchmarks.md)
    finally:
        torch.set_num_threads(threads)
