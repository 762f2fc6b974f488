"""The paper's numbers (success %, reward 0-4), as printed in its Tables 1-5, for the side-by-side."""

from __future__ import annotations

# Table 1: FIST; (dataset, demos) -> task -> (success %, reward)
TABLE1 = {
    ("subtask_local", 0): {"task1": (0, 0.0), "task2": (0, 0.05), "task3": (0, 0.0)},
    ("subtask_local", 1): {"task1": (0, 0.85), "task2": (0, 0.6), "task3": (35, 2.4)},
    ("subtask_local", 10): {"task1": (65, 3.5), "task2": (45, 2.45), "task3": (80, 3.7)},
    ("ideal", 0): {"task1": (0, 2.45), "task2": (20, 2.45), "task3": (80, 3.4)},
    ("ideal", 1): {"task1": (35, 3.0), "task2": (55, 3.1), "task3": (65, 2.95)},
    ("ideal", 10): {"task1": (80, 3.75), "task2": (55, 3.0), "task3": (60, 3.0)},
}

# Tables 2 and 4: fine-tuned on one demo; agent -> task -> (success %, reward)
FINETUNED = {
    "bc": {"task1": (0, 1.2), "task2": (0, 0.3), "task3": (10, 1.65), "task4": (0, 0.85), "task5": (0, 1.2)},
    "gcbc": {"task1": (70, 3.55), "task2": (65, 3.45), "task3": (10, 1.95), "task4": (0, 0.65), "task5": (40, 2.8)},
    "fist": {"task1": (0, 0.85), "task2": (0, 0.6), "task3": (35, 2.4), "task4": (20, 2.8), "task5": (10, 1.45)},
    "switch_cls": {"task1": (70, 3.5), "task2": (40, 2.3), "task3": (35, 3.05), "task4": (10, 1.85), "task5": (25, 2.35)},
    "switch_oldvae": {"task1": (5, 2.55), "task2": (35, 2.6), "task3": (0, 1.95), "task4": (25, 2.05), "task5": (25, 2.4)},
    "switch_vae": {"task1": (70, 3.55), "task2": (95, 3.9), "task3": (10, 2.45), "task4": (0, 1.2), "task5": (40, 2.6)},
}

# Tables 3 and 5: without skill fine-tuning
FROZEN = {
    "fist": {"task1": (0, 0.0), "task2": (0, 0.05), "task3": (0, 0.1), "task4": (0, 0.0), "task5": (0, 0.05)},
    "switch_cls": {"task1": (55, 3.0), "task2": (50, 2.8), "task3": (0, 0.8), "task4": (5, 1.45), "task5": (0, 0.95)},
    "switch_oldvae": {"task1": (10, 2.95), "task2": (90, 3.75), "task3": (10, 2.8), "task4": (20, 1.75), "task5": (30, 2.3)},
    "switch_vae": {"task1": (5, 1.05), "task2": (85, 3.6), "task3": (40, 3.04), "task4": (5, 1.4), "task5": (50, 2.65)},
}

LABELS = {"replay": "replay (open loop)", "nn": "nn (demo look-up)", "bc": "BC", "gcbc": "GCBC", "fist": "FIST",
          "switch_cls": "Switch (CLS)", "switch_oldvae": "Switch (OldVAE)", "switch_vae": "Switch (VAE)",
          "fist_mean": "FIST, mean z (diagnostic)", "fist_oracle": "decoder, q_phi's z (diagnostic)",
          "switch_cls_hyst": "Switch (CLS, hysteresis)", "switch_cls_dwell": "Switch (CLS, dwell)",
          "switch_vae_stall": "Switch (VAE, stall)",
          "switch_rel": "Switch (relative scan)"}
