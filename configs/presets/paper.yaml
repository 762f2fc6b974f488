# The paper's scale (Table 7 step counts); data as the default (the original data had 567 demos).
data:
  play:
    demos: 600
    sets: 24
  targets:
    demos: 10
# Training at Table 7's scale. Epoch counts become steps with 1 epoch = N / batch_size steps,
# N = 137k transitions (the size of the FIST kitchen data, which our 600-demo play data
# matches to within ~10%: see docs/training.md): skill VAE 200 epochs x 137k / 128 = 214k steps;
# distance 500 epochs x 137k / 1024 = 67k steps. GCBC 2M and classifier 200k are steps already;
# BC is trained like GCBC. Days of CPU time: a GPU run (trainer.accelerator=gpu) is the intent.
trainer:
  log_every_n_steps: 200       # curve resolution (steps)
  checkpoint_every_n_steps: 5000  # resumable every 5k steps
skill_vae:
  max_steps: 214000            # 200 epochs (Table 7)
distance:
  max_steps: 67000             # 500 epochs (Table 7)
gcbc:
  max_steps: 2000000           # 2M steps (Table 7)
bc:
  max_steps: 2000000           # as GCBC
classifier:
  max_steps: 200000            # 200k steps (Table 7)
