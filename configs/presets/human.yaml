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
trainer:
  log_every_n_steps: 50
  checkpoint_every_n_steps: 500
paper:
  out: docs/human        # results.md, results.json and img/ of this world
  readme: README.md      # its headline table, in the README's own block beside the default world's
  readme_block: results-human
  bases: [docs/human, docs/human/rerun-seed1]  # pooled into docs/human/pooled.md and the README block
