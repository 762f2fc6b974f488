# Skill-effectiveness classifier f(s, g) (paper Sec. 2.4.1, Algorithm 5; Table 7).
classifier:
  max_steps: 15000        # optimiser steps (default preset, ~9 ms each on one CPU thread); paper: 200k (presets/paper.yaml)
  batch_size: 256         # (s, g, y) per batch: 1/3 positive, 1/3 buffer negative, 1/3 fake (Table 7)
  lr: 5.0e-4              # Adam learning rate (Table 7)
  hidden: 400             # units per hidden layer (Table 7)
  n_hidden: 2             # hidden layers, ReLU; sigmoid output (Table 7)
  horizon_range: [5, 15]  # H' ~ U[H_min, H_max], positive goal g = s_{t+H'-1} (Table 7)
  fake_states: uniform    # sigma(s): uniform = per-dim box of the training states widened by fake_margin x range; gaussian = N(mean, ((1+fake_margin) std)^2)
  fake_margin: 0.1        # widening of sigma(s) beyond the data
  val_fraction: 0.05      # share of episodes held out (split by episode)
  batches_per_epoch: 1000 # training batches per epoch
  val_batches: 10         # validation batches (the same ones every epoch)
  demo_share: 0.0         # share of each batch from target demos (fine-tuning)
  num_workers: 0          # DataLoader workers
