# lit-switch finetune: adapt the pretrained components to the target demo(s) (paper Sec. 4.3, App. C.2).
# The target is `task` (configs/pretrain.yaml): task1..task5 or any 4 distinct subtasks
# (task=MW-BB-TB-SC, task=[microwave,'bottom burner','top burner','slide cabinet']).
demos: 1                 # target demos to fine-tune on (the first N); 0 = no fine-tuning, agents use @pretrained
demo: null               # a D4RL hdf5 / Minari dataset holding demos of `task`; null = generated targets split or recorded by the expert
finetune_skills: true    # false: keep the pretrained skill VAE (Tables 3 and 5); GCBC is fine-tuned all the same
finetune:
  source_alias: null     # alias of the versions fine-tuned from; null = the pretrained alias of this preset and dataset (pretrained, pretrained-smoke, pretrained-ideal-<task>: registry/aliases.py)
  components: [skill_vae, distance, gcbc, bc, classifier]  # what is fine-tuned: every component, as the paper does (Sec. 4.3:
                         # "for every method, we first trained the model with the offline dataset and then fine-tuned it")
  evaluate: true         # run the evaluation callback after fine-tuning (its result lands in the fine-tuning run)
  experiment: lit-switch-finetune  # MLflow experiment of the fine-tuning runs
  skill_vae:
    epochs: 500          # passes over the demo's skill windows (Table 7: 500, ten times FIST's 50 for one demo instead of ten)
    batch_size: 128      # windows per batch (FIST: 128)
    demo_share: 0.1      # share of each batch from the demo, the rest offline windows, for the steps the epochs above
                         # give: not the paper's (C.2: the demo alone, 1.0, which restores it); chosen on the
                         # development stream of the five tasks, mean skill-agent success 42% at 1.0 -> 86%
                         # (docs/notes/imitation-log.md, "Mixing offline windows into the skill fine-tuning")
    optimizer: radam     # radam (FIST's fine-tuning optimiser: its rectification starts with small steps; task1 FIST
                         # 0% -> 30% on the development stream, docs/notes/closed-loop.md) | adam | null: the pretrained module's
    lr: null             # null: the pretrained module's (1e-3)
  distance:
    epochs: 50           # passes over the demo's anchor/positive pairs (Table 7: 50)
    batch_size: 1024     # pairs per batch (Table 7)
  gcbc:
    max_steps: 5000      # optimiser steps (Table 7: 100k; the paper preset sets it); 20k measured no better on
                         # task1 over 3 fine-tuning seeds, the seed decides (docs/notes/closed-loop.md)
    demo_share: 0.02     # share of each batch from the demo(s), the rest offline (paper C.2: 2%)
    lr: null             # null: the pretrained module's (5e-4, Table 7); 5e-5 measured no better at the bottom-burner knob
                         # of MW-SC-BB-K (docs/notes/closed-loop.md section 8)
    ema: 0.999           # decay per optimiser step of an exponential moving average of the weights: the average is
                         # what is registered | null: the last step's weights (before 2026-12-18); chosen on the
                         # development stream, GCBC over tasks 1-5 x 3 fine-tuning seeds 87% -> 94% (docs/notes/closed-loop.md s. 8)
    skip_start_pause: false  # true: fit the demo from the first step its arm moves (data/trajectory.py, start_pause),
                         # without the leading steps where it stands still at the reset; measured no better on the
                         # unseen orders (docs/notes/imitation-log.md, "What stops GCBC on the unseen orders")
    l2sp: null           # alpha of an L2-SP penalty (alpha/2) ||theta - theta_pretrained||^2 (Li et al. 2018) | null: none
    demo_noise: null     # sigma (rad) of noise on the demo rows' arm joints, labels kept (noise injection) | null: none
  bc:
    max_steps: 5000      # as GCBC
    demo_share: 0.02     # as GCBC
    lr: null             # as GCBC
    ema: 0.999           # as GCBC (the baseline fine-tuned as GCBC is)
    skip_start_pause: false  # as GCBC
    l2sp: null           # as GCBC
    demo_noise: null     # as GCBC
  classifier:
    max_steps: 2000      # optimiser steps (Table 7 gives no fine-tuning budget for it; ~9 ms each, about 20 s)
    demo_share: 0.02     # share of each batch from the demo(s)
