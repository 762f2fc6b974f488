# Dataset generation (lit-switch data generate) and the learner's view of the data.
out: null                # output folder of `data generate`; null = ${paths.data}/<preset> under the project root; relative = from the cwd
data:
  play:
    demos: 600           # long-horizon demos kept (each does 4 distinct subtasks, all completed)
    sets: 24             # distinct 4-subtask sets covered (the original data has 24); the 5 targets always among them
    max_steps: 320       # recorded steps per demo (post-reward window of the last subtask); stored demos are cut after it
    chains: []           # extra 4-subtask sets that must be in play, e.g. ['MW-K-TB-LS'] or ['microwave,kettle,top burner,light switch']; the rest of `sets` is drawn from the seed
  targets:
    demos: 10            # held-out demos per target task (separate seed stream); one-shot uses the first
  state_view: positions  # positions: 30 = robot qpos (9) + object qpos (21), the original state without its goal block
                         # full: the 59-d FrankaKitchen-v1 observation (velocities included)
