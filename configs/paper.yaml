# lit-switch paper (make paper): the paper's Tables 1-5 and Figures 4-5 from our own runs, plus
# the questions it left open, written to ${paper.out}/results.md (docs/results.md). Every job
# is a fine-tuning or an evaluation logged to MLflow and tagged paper.key: a rerun reuses what
# is registered and evaluated, so an interrupted `make paper` continues where it stopped
# (paper.key: the job, the data, the pretrained versions and every setting that changes its result,
# so a changed default runs the job again instead of reusing a stale one; paper/runner.py).
# Each job is a Ray task (paper/cluster.py): on a local Ray of `workers` CPUs (configs/base.yaml;
# 0 = all cores) or, with RAY_ADDRESS set, on that cluster (docs/registry.md); the results are the
# same for any number of nodes and CPUs (tests/test_paper_ray.py; the episodes' blocks do not
# depend on the env-process count, evaluation/envs.py; docs/benchmarks.md, ray_nodes).
report: false                # true: write results.md from what the store holds, running nothing; one line naming
                             # the jobs that are missing otherwise. partial: the same from the jobs done so far (a
                             # run still going or interrupted): missing cells read –, the header names what is missing
paper:
  out: docs                  # results.md and img/*.png (relative to the project root)
  tasks: [task1, task2, task3, task4, task5]  # Tables 2-5 (Tables 2/3: task1-3, Tables 4/5: task4-5)
  seeds: [0]                 # fine-tuning seeds per cell; >1 (the paper preset) reports the spread across them
  agents: [replay, nn, bc, gcbc, fist, switch_cls, switch_oldvae, switch_vae]  # Tables 2/4 (replay, nn: no-learning rows)
  frozen_agents: [fist, switch_cls, switch_oldvae, switch_vae]  # Tables 3/5: finetune_skills=false
  table1:
    tasks: [task1, task2, task3]
    demos: [0, 1, 10]        # 0 = the pretrained skills as they are (the paper's 0-shot)
    ideal: true              # the ideal-dataset columns: skills pretrained on ideal-<task> (play minus the target's set)
    skill_steps_demos: 1     # the skill VAE gets finetune.skill_vae.epochs x this / demos epochs: 10 demos get
                             # 50 epochs (FIST's setting), the same optimiser steps as 500 epochs of one demo
  unseen: [MW-BB-TB-SC, MW-SC-BB-K, SC-LS-K-MW]  # in no play demo: a canonical set play lacks, and two
                             # non-canonical orders (transitions play never shows) the expert performs
  sensitivity:
    tasks: [task2, task4]    # task2 fixed before any result was seen (the paper's best Switch task); task4 added
                             # after task2 showed no success at any setting: there the sweep can show an edge
    alpha_scales: [0.25, 0.5, 1.0, 2.0, 4.0]  # alpha = scale x the calibrated mean error (switch.auto_scale)
    cls_thresholds: [0.1, 0.3, 0.5, 0.7, 0.9]
  lookup:
    agents: [gcbc, fist]     # plus the Switch variant with the highest mean success in Tables 2/4
  probe:
    trials: 10               # the closed-loop probe of every task (lit-switch probe; development stream); 0 = none
  start:
    sigmas: [0.0, 0.02, 0.05, 0.1]  # success against sigma: episodes from the demo's first state + N(0, sigma^2) on
                             # the arm (evaluate.start=demo), every agent and task (evaluation stream)
    replay_max: 0.25         # the demo-centred Tables 2-5 use the smallest sigma at which replay succeeds in at
                             # most this share on every task, measured on the development stream
  cpus: 1                    # CPUs each job asks Ray for; its env processes (evaluate.workers) and a pretraining's
                             # side-by-side fits (workers) are sized to what it gets
  gpus: 0                    # GPUs each job asks Ray for (with trainer.accelerator=gpu)
