# lit-switch probe: every subtask of the target, started from the demo's own state shortly before
# it (evaluation/probe.py). Development seed stream only: choices are made here, the tables use
# the evaluation stream.
trials: 10                 # episodes per agent and subtask
probe:
  diagnostics: [fist_mean, fist_oracle]  # oracle rows of the skill path added to `agents` (FIST with
                           # q_psi's mean z; the decoder with q_phi's z of the demo's own window)
  seed: 0                  # development seed stream (apart from play, targets, evaluation)
  arm_std: 0.03            # rad, N(0, arm_std^2) on the 7 arm joints of each start (as the reset's noise)
  mode: subtasks           # subtasks: each subtask from where its crop window opens (less lead), so the trial holds the
                           # subtask alone | transits: each from the step after the previous subtask's reward (the
                           # first from the demo's first state), so the transit and the approach are inside the trial
  lead: 0                  # subtasks mode: steps before the subtask's crop window opens (0: the first state its subtask-local data holds)
  budget_factor: 2.0       # a trial succeeds if the subtask completes within this x the demo's own steps to it
  min_budget: 40           # ... and at least this many steps
  block: 5                 # trials per block of episodes (as evaluate.block): 10 trials = 2 blocks, one per core on 2 cores
  experiment: lit-switch-probe  # MLflow experiment of the probe runs
