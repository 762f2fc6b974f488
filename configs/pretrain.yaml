# lit-switch pretrain: which components to train on which dataset split.
dataset: subtask_local      # subtask_local (the play data cropped around each subtask) | ideal (needs task=)
task: null                  # task1..task5: the target task whose ideal dataset is used (dataset=ideal)
components: [skill_vae, distance, gcbc, bc, classifier]  # trained in this order; a subset, e.g. [gcbc,classifier]
resume: false               # true: continue interrupted runs from their last checkpoint, skip finished ones
