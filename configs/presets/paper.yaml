# The paper's scale (Table 7 step counts); data as the default (the original data had 567 demos).
data:
  play:
    demos: 600
    sets: 24
  targets:
    demos: 10
# Training at Table 7's scale. Epoch counts become steps with 1 epoch = N / batch_size steps,
# N = 99,250 transitions (the default subtask_local split: 2400 crops of the 600 play demos;
# see docs/training.md): skill VAE 200 epochs x 99,250 / 128 = 155k steps; distance 500 epochs
# x 99,250 / 1024 = 48.5k steps. GCBC 2M and classifier 200k are steps already; BC is trained
# like GCBC. Days of CPU time: a GPU run (trainer.accelerator=gpu) is the intent.
trainer:
  log_every_n_steps: 200       # curve resolution (steps)
  checkpoint_every_n_steps: 5000  # resumable every 5k steps
skill_vae:
  max_steps: 155000            # 200 epochs (Table 7)
distance:
  max_steps: 48500             # 500 epochs (Table 7)
gcbc:
  max_steps: 2000000           # 2M steps (Table 7)
bc:
  max_steps: 2000000           # as GCBC
classifier:
  max_steps: 200000            # 200k steps (Table 7)
# Fine-tuning at Table 7's budgets (skill VAE 500 epochs and distance 50 are the defaults already).
finetune:
  gcbc:
    max_steps: 100000          # 100k steps (Table 7)
  bc:
    max_steps: 100000          # as GCBC
# make paper PRESET=paper: the paper's 20 seeds as 20 runs per cell over 4 pretrainings, 20 episodes each.
# Weeks of CPU at these budgets: `lit-switch paper preset=paper dry_run=true` prints the plan and its cost.
paper:
  runs: 20
  pretrainings: 4
  episodes: 20
  table1:
    runs: 5
  other_runs: 5
