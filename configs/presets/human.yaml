# The human world (docs/worlds.md): play and target demos from a demonstrator with a person's
# tempo, route modes, pauses, overshoots and regrasps (kitchen/expert/human.py), labelled with
# the executed actions as teleoperation records them, cropped with the paper's Table 6 windows
# as printed. Its data, models (@pretrained-human) and make paper live under their own names.
data:
  world: human
  world_version: 3     # docs/worlds.md: fixed; four of the six realism criteria met, the two it misses named
  play:
    demos: 566           # the paper's data: 566-567 human demos over 24 sets
    sets: 24
    noise: 0.05          # the same demonstrator records play and targets
    labels: executed
  targets:
    demos: 10
    noise: 0.05
    labels: executed
  crop:
    windows: table6
finetune:
  gcbc:                  # the one-demo GCBC of this world: the defaults (configs/finetune.yaml), kept on its development
    max_steps: 5000      # sweep (docs/notes/imitation-log.md, "The one-demo GCBC in the human world"; 6 runs over 2
    demo_share: 0.02     # pretrainings, tasks 1-2): default 13% [0, 28] / 11% [2, 28]; no share (5-20%), budget
    ema: 0.999           # (2.5k-20k), look-up (learned, window, goal offset), L2-SP or demo noise above it beyond
                         # its interval; the demo decides most of it (demo 0: 35-40% on task1, demos 1-2: 0-5%)
trainer:
  log_every_n_steps: 50
  checkpoint_every_n_steps: 500
switch:
  stall: 0               # the paper's three switches keep their rules as printed; the stall hand-over is its own row
  vae_stall: 20          # switch_vae_stall, the declared variant: on this world's development runs Switch (VAE) with
                         # the hand-over after 20 stalled steps had the best mean of tasks 1-2 (18 / 7%, 12.5% against
                         # Switch (VAE)'s 10.4%, within every interval; docs/notes/imitation-log.md, "The switches on
                         # the development runs"), the rule stated before those rows were read
paper:
  out: docs/human/base2  # results.md, results.json and img/ of this world's test base 2 (paper.seed)
  seed: 2                # the first base read with the declared variant below; bases 0 and 1 (docs/human/results.md,
                         # docs/human/rerun-seed1/) were read with Switch (VAE) declared and stay as that record
                         # (docs/protocol.md, the protocol log)
  readme: README.md      # its headline table, in the README's own block beside the default world's
  readme_block: results-human
  bases: [docs/human/base2]  # the bases of this declaration, pooled into docs/human/base2/pooled.md and the README block
  declared: switch_vae_stall  # declared on the development runs of tasks 1-2 before base 2 ran (the rule and figures above)
  variants: [switch_cls_hyst, switch_cls_dwell, switch_rel, switch_vae_stall]
