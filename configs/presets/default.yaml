# The embedded default: what `make all` / `make pretrain` run on 2 CPU cores.
data:
  play:
    demos: 600
    sets: 24
  targets:
    demos: 10
