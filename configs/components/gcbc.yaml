# Goal-conditioned BC (paper Sec. 2.3, Algorithm 1; Table 7).
gcbc:
  max_steps: 100000       # optimiser steps (default preset, ~8 ms each on one CPU thread; the probe's learning curve
                          # saturates at 75k, docs/notes/closed-loop.md; 20k before); paper: 2M (presets/paper.yaml)
  batch_size: 256         # (s_t, g, a_t) triples per batch (Table 7)
  lr: 5.0e-4              # Adam learning rate (Table 7)
  hidden: 400             # units per hidden layer (Table 7)
  n_hidden: 2             # hidden layers, ReLU; tanh output (Table 7)
  horizon_range: [5, 20]  # H' ~ U[H_min, H_max], goal g = s_{t+H'-1} (Table 7, Algorithm 1)
  val_fraction: 0.05      # share of episodes held out (split by episode)
  batches_per_epoch: 1000 # training batches per epoch
  val_batches: 10         # validation batches (the same ones every epoch)
  demo_share: 0.0         # share of each batch from target demos: 0.02 when fine-tuning (paper C.2)
  num_workers: 0          # DataLoader workers
