# Contrastive distance for subgoal look-up (paper App. A.2, eq. 3; Table 7; FIST critic).
distance:
  max_steps: 4000         # optimiser steps (default preset, ~23 ms each on one CPU thread); paper: 500 epochs (presets/paper.yaml)
  batch_size: 1024        # anchor/positive pairs per batch; in-batch negatives (Table 7)
  lr: 1.0e-3              # Adam learning rate (FIST)
  embed_dim: 32           # dim of h(s) (Table 7)
  hidden: 128             # units per hidden layer of h (Table 7)
  n_hidden: 2             # hidden layers of h (Table 7)
  horizon: ${skill_vae.horizon}  # positives s_{t+k}, 1 <= k <= H, same episode
  val_fraction: 0.05      # share of episodes held out (split by episode)
  batches_per_epoch: 1000 # training batches per epoch
  val_batches: 10         # validation batches (the same ones every epoch)
  demo_share: 0.0         # share of each batch from target demos (fine-tuning)
  num_workers: 0          # DataLoader workers
