# The lightning.Trainer every component is fitted with (lit-switch pretrain); max_steps comes
# from each component's own section (e.g. gcbc.max_steps).
trainer:
  accelerator: cpu            # cpu | gpu | auto (Lightning accelerator)
  devices: 1                  # processes (CPU) or GPUs per node; >1 with strategy=ddp
  strategy: auto              # auto | ddp | ddp_spawn | ... (trainer.strategy=ddp trainer.devices=2)
  num_nodes: 1                # machines; multi-node is the same command on each with MASTER_ADDR etc.
  precision: 32-true          # Lightning precision (32-true | bf16-mixed | 16-mixed on GPU)
  num_threads: 1              # torch.set_num_threads per process; 1 measured 10x faster than 2 on a busy 2-core machine
                              # (docs/training.md); 0 = torch's default (DDP divides the cores itself)
  flush_denormal: true        # float32 denormals computed as zero (torch.set_flush_denormal): the distance net's
                              # InfoNCE softmax goes denormal ~100 steps in and its steps got 3-4x slower; its weights
                              # came out bit-identical with flushing (bench/denormals.py, docs/benchmarks.md)
  log_every_n_steps: 50       # how often train/* metrics reach MLflow
  steps_per_call: 50          # optimiser steps per Lightning training step (a chunk of batches, manual optimisation):
                              # Lightning's per-batch bookkeeping is paid once per chunk; same batches, order and
                              # weights as 1 (tests/test_chunked_training.py). Reduced to a divisor of log_every_n_steps,
                              # checkpoint_every_n_steps, batches_per_epoch and an int val_check_interval, so all
                              # counts stay in optimiser steps (default preset 50, smoke 5). 1 = one step per
                              # Lightning step. 50 measured best of 1/10/25/50 (bench/training_throughput.py,
                              # docs/benchmarks.md); 50 is the largest divisor of log_every_n_steps=50
  progress_bar: true          # Lightning's progress bar on the terminal
  checkpoint_every_n_steps: 500  # a resumable last.ckpt this often (under <mlruns>/checkpoints/)
  snapshot_every: 0           # >0: also the weights-only form every N steps, <checkpoints>/<fit>/snapshots/step-N
                              # (learning curves in closed loop: scripts/learning_curve.py); 0 = none
  val_check_interval: null    # steps between validations; null = Lightning's default (each epoch)
  limit_val_batches: null     # validation batches per check; null = all of them
  deterministic: false        # torch deterministic algorithms (slower; the seed already fixes a CPU run)
