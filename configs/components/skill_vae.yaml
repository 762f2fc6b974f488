# Skill VAE + inverse skill dynamics (paper Sec. 2.2, eq. 1-2; Table 7; FIST code for the rest).
skill_vae:
  max_steps: 32000        # optimiser steps (default preset, ~48-53 ms each on one CPU thread; the probe's learning curve:
                          # 0.90 / 0.93 on task1 / task2 at 32k, 0.95 / 1.00 at 40k, which `make all` could not afford
                          # within its hour, docs/notes/closed-loop.md; 8k before); paper: 200 epochs (presets/paper.yaml)
  batch_size: 128         # windows per batch (Table 7)
  optimizer: adam         # adam | radam (FIST's; its un-normalised first steps threw q_psi to NaN: docs/components.md)
  lr: 1.0e-3              # learning rate (FIST)
  grad_clip: 100.0        # clip the total gradient norm to this: a guard against eq. 2's 1/var_psi spikes (docs/components.md); null = off
  z_dim: 10               # skill dimension (Table 7)
  horizon: 10             # H: actions per skill window, H + 1 states (Table 7)
  hidden: 128             # units of the LSTM encoder, decoder and q_psi (Table 7)
  decoder_layers: 5       # hidden layers of the closed-loop decoder pi(a|s,z) (Table 7)
  prior_layers: 5         # hidden layers of q_psi(z|s,g) (Table 7; FIST's code has 6)
  batch_norm: true        # BatchNorm1d + LeakyReLU(0.2) in decoder and q_psi (FIST)
  beta: 5.0e-4            # KL weight on the per-dimension KL (FIST; eq. 1)
  prior_weight: 1.0       # weight of eq. (2), KL(sg[q_phi] || q_psi)
  goal_offset: 10         # q_psi goal g = s_{t+goal_offset}: 10 = s_{t+H} (FIST, H-step look-ahead), 9 = s_{t+H-1} (eq. 2)
  recon_z: mean           # z of reconstruction_error (Algorithm 3): mean of q_phi | sample
  val_fraction: 0.05      # share of episodes held out (split by episode)
  batches_per_epoch: 1000 # training batches per epoch (validation runs after each)
  val_batches: 10         # validation batches (the same ones every epoch)
  demo_share: 0.0         # share of each batch from target demos (fine-tuning; paper: 0 for skills)
  num_workers: 0          # DataLoader workers (0: batches built in the training process)
