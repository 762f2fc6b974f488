# Tiny and fast: for tests and a first look (all of it in a minute or two on 2 cores).
data:
  play:
    demos: 12            # 12 + 5 x 2 targets = 22 expert episodes: under a minute on 2 cores
    sets: 7              # the 5 targets + 2: a held-out in-play chain for each protocol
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
# Fine-tuning, evaluation and the paper's plan (lit-switch finetune / evaluate / paper
# preset=smoke): the same plumbing check, so `make paper PRESET=smoke` runs every table end to end
# on this preset's data (2 target demos per task) instead of the default's budgets.
seeds: 4                       # evaluation episodes per agent
finetune:
  skill_vae:
    epochs: 10
  distance:
    epochs: 10
  gcbc:
    max_steps: 20
  bc:
    max_steps: 20
  classifier:
    max_steps: 20
paper:
  out: outputs/paper-smoke     # untracked: a smoke run never writes over the shipped docs/results.*
  runs: 2                      # the default's grid, small: 2 runs over 2 pretrainings, 2 episodes each
  pretrainings: 2
  episodes: 2
  bootstrap:
    reps: 200
  heldout:
    count: 2                   # one in play, one not, per protocol
    check_episodes: 1
  table1:
    demos: [0, 1, 2]
    runs: 1
  unseen: [MW-BB-TB-SC]        # one unseen order (its demo recorded by the expert)
  sensitivity:
    alpha_scales: [0.5, 2.0]
    cls_thresholds: [0.5]
  probe:
    trials: 2
  start:
    sigmas: [0.0, 0.05]
