# Dataset generation (lit-switch data generate) and the learner's view of the data.
out: null                # output folder of `data generate`; null = ${paths.data}/<preset> under the project root; relative = from the cwd
data:
  world: default         # default: the scripted expert | human: a person's tempo, route modes, pauses, overshoots and
                         # regrasps (kitchen/expert/human.py; preset=human sets it with the rest of that world)
  world_version: null    # the human world's version (kitchen/expert/human.py VERSIONS); null: its current one
  draft_world: false     # true: train and evaluate in a human world that misses a realism criterion (a draft)
  play:
    demos: 600           # long-horizon demos kept (each does 4 distinct subtasks, all completed)
    sets: 24             # distinct 4-subtask sets covered (the original data has 24); the 5 targets always among them
    max_steps: 320       # recorded steps per demo (post-reward window of the last subtask); stored demos are cut after it
    chains: []           # extra 4-subtask sets that must be in play, e.g. ['MW-K-TB-LS'] or ['microwave,kettle,top burner,light switch']; the rest of `sets` is drawn from the seed, among the sets no chain covers in any order
    noise: 0.1           # std of the expert's AR(1) arm action noise while recording play (kitchen/expert/style.py);
                         # 0.05 before the closed-loop work (docs/notes/closed-loop.md)
    labels: intended     # intended: the expert's action before the noise, at the state the noise led to (DART:
                         # the data shows recoveries) | executed: the action sent to the env (before the closed-loop work)
  targets:
    demos: 10            # held-out demos per target task (separate seed stream); one-shot uses the first
    noise: 0.05          # the target demos' action noise (the demonstration a user would record)
    labels: executed     # the target demos' actions: what the env executed (replay reproduces the demo from its start)
  expert:
    grasp: visible       # visible: the gripper closes on arrival at the handle, a function of the state | timer: the
                         # earlier expert (closes after a standstill, counted in steps; a Markov policy stalls there)
    push: approach       # approach: the light-switch and slide plans close the fingers on the way into the pre-point and open
                         # them on the retreat, inside the crops | transit: the earlier expert (closes them at the start of
                         # the transit, outside every crop: GCBC never learns it and stalls on the unseen orders, closed-loop.md s. 7)
  crop:
    windows: fitted      # fitted: subtask-local windows from the expert's phase log (data/crop.py) | table6: the paper's
    coverage: 0.99       # fitted windows hold the contact-to-release of this share of the play demos ...
    lead: 8              # ... and this many steps of the approach before the contact (21.6% of the default play removed; paper 30%)
  state_view: positions  # positions: 30 = robot qpos (9) + object qpos (21), the original state without its goal block
                         # full: the 59-d FrankaKitchen-v1 observation (velocities included)
