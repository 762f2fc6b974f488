# The embedded default: what `make all` / `make pretrain` run on 2 CPU cores.
data:
  play:
    demos: 600
    sets: 24
  targets:
    demos: 10
# Training: the step counts and batch sizes of configs/components/*.yaml are the default preset
# (their comments give the paper's counts); the trainer as configs/trainer.yaml.
trainer:
  log_every_n_steps: 50        # train/* curve resolution in MLflow
  checkpoint_every_n_steps: 500  # at most 500 steps lost to an interruption (resume=true)
# make paper on this preset writes the README's headline table (paper/headline.py)
paper:
  readme: README.md
  bases: [docs, docs/rerun-seed1]  # pooled into docs/pooled.md and the README block (protocol.md, "Bases")
