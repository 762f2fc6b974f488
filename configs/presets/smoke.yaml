# Tiny and fast: for tests and a first look (all of it in a minute or two on 2 cores).
data:
  play:
    demos: 12            # 12 + 5 x 2 targets = 22 expert episodes: under a minute on 2 cores
    sets: 6
  targets:
    demos: 2
# Training (lit-switch pretrain preset=smoke): all five components in well under 3 minutes on
# 2 cores; a plumbing check (fit, checkpoint, log, register, load), not a trained agent.
trainer:
  log_every_n_steps: 5         # curves with a few points even in a 20-step fit
  checkpoint_every_n_steps: 10 # a last.ckpt twice per fit (the resume test interrupts after it)
skill_vae:
  max_steps: 20                # optimiser steps
  batch_size: 32               # windows per batch
  batches_per_epoch: 10        # validation every 10 steps
  val_batches: 2               # validation batches
distance:
  max_steps: 20
  batch_size: 128
  batches_per_epoch: 10
  val_batches: 2
gcbc:
  max_steps: 20
  batch_size: 64
  batches_per_epoch: 10
  val_batches: 2
bc:
  max_steps: 20
  batch_size: 64
  batches_per_epoch: 10
  val_batches: 2
classifier:
  max_steps: 20
  batch_size: 64
  batches_per_epoch: 10
  val_batches: 2
