# BC baseline: GCBC's net without the goal (paper Sec. 4; sizes and optimiser as GCBC).
bc:
  max_steps: 10000        # optimiser steps (default preset, ~9 ms each on one CPU thread); paper: as GCBC, 2M (presets/paper.yaml)
  batch_size: 256         # (s_t, a_t) pairs per batch
  lr: 5.0e-4              # Adam learning rate
  hidden: 400             # units per hidden layer
  n_hidden: 2             # hidden layers, ReLU; tanh output
  val_fraction: 0.05      # share of episodes held out (split by episode)
  batches_per_epoch: 1000 # training batches per epoch
  val_batches: 10         # validation batches (the same ones every epoch)
  demo_share: 0.0         # share of each batch from target demos (fine-tuning)
  num_workers: 0          # DataLoader workers
