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
pool: false                  # true: write the pooled report of paper.bases (pooled.md, pooled.json, the README block)
                             # from their results.json alone, running nothing and reading no store
dry_run: false               # true: print the plan (every job, its kind, an estimate of its cost and whether the store holds it) and run nothing
paper:
  out: docs                  # results.md, results.json and img/*.png (relative to the project root)
  readme: null               # a README whose <!-- BLOCK:begin/end --> block gets the headline table (the default
                             # and human presets: README.md); null = none
  readme_block: results      # BLOCK: the block of this world's table (the human preset: results-human)
  tasks: [task1, task2, task3, task4, task5]  # Tables 2-5 (Tables 2/3: task1-3, Tables 4/5: task4-5)
  bases: []                  # the results folders of this world's bases (paper.seed 0, 1, ...), base 0's first: after a
                             # run of any of them, and with pool=true, every one that holds a results.json is pooled
                             # into <first>/pooled.md and pooled.json (paper/pool.py), and the README block
                             # (paper.readme) is written from the pool; [] = none, the block is this base's
  seed: 0                    # base of the runs' seeds (pretrainings, demos, fine-tuning seeds, test episodes; paper/runs.py),
                             # apart from `seed`, which fixes the dataset: another base reruns the tables in the same world
  runs: 5                    # R: runs per cell of Tables 2-5 and the held-out sequences; run r = its own test demo,
                             # fine-tuning seed and episodes, on pretraining r mod P
  pretrainings: 2            # P: pretrainings the runs spread over (base 0's first is make pretrain's @pretrained)
  episodes: 10               # E: test episodes per run (a run's success is the mean over them; the runs are the interval's axis)
  other_runs: 1              # runs of the other experiments (unseen orders, look-up, start distance, demo-centred tables)
  declared: switch_vae       # the one Switch variant reported beside the best of three, declared on the development
                             # protocol before any test table ran (results.md's header says on what)
  logs: outputs/paper-logs   # each job's own output (stdout and stderr), one file per job under <logs>/<preset>/base<seed>/,
                             # also logged to the job's MLflow run (logs/); the driver's terminal shows only its display
  pretrain_default: false    # true: run make pretrain's default pretraining (resume=true) first where the plan reads it
                             # (make paper and make paper-dev do; a rerun base reads none and skips it); false: require it
  reuse: code                # code: a finished job is reused only when the same code ran it (a digest of src/ and configs/
                             # is in its key) | any: whatever code ran it (say so when you publish the tables)
  cost:                      # dry_run's estimate (paper/cost.py): per optimiser step on one CPU thread, per agent-episode
    step_ms: {skill_vae: 50, distance: 23, gcbc: 8, bc: 9, classifier: 9}  # configs/components/*.yaml
    episode_s: 1.05          # core-seconds per agent-episode (make all: 8 agents x 20 episodes in 1.4 min on 2 cores)
    cores: 2                 # the machine the estimate's wall time is for
  bootstrap:
    reps: 2000               # stratified-bootstrap resamples per interval (rliable)
    seed: 0                  # its random state: the same runs give the same intervals
  heldout:
    count: 6                 # 4-subtask sequences per protocol, half among the play chains, half not (paper/heldout.py)
    test_seed: 1             # the test protocol's draw (read only by the final tables)
    dev_seed: 2              # the development protocol's draw (where agent-side choices are made)
    check_episodes: 3        # the expert must complete this many of its own episodes of a sequence for it to be drawn
    protocols: [test]        # whose sequences run: the development draw serves choices, not the final tables, so it runs
                             # on its own (make paper-dev: [development], before any test sequence is read); [test, development]: both
    where: [in_play, not_in_play]   # which kinds of sequence run ([not_in_play]: the sequences play lacks alone)
  agents: [replay, nn, bc, gcbc, fist, switch_cls, switch_oldvae, switch_vae]  # Tables 2/4 (replay, nn: no-learning rows)
  frozen_agents: [fist, switch_cls, switch_oldvae, switch_vae]  # Tables 3/5: finetune_skills=false
  variants: [switch_cls_hyst, switch_cls_dwell, switch_rel]  # switching rules beyond the paper's, rows beside its three in
                           # Tables 2/4 and the held-out sequences: an evaluation of each run's fine-tuned models
                           # (jobs.variant_jobs); declared on the development protocol before the held-out test
                           # sequences were read; [] = none
  table1:
    tasks: [task1, task2, task3]
    demos: [0, 1, 10]        # 0 = the pretrained skills as they are (the paper's 0-shot)
    ideal: true              # the ideal-dataset columns: skills pretrained on ideal-<task> (play minus the target's set)
    runs: 2                  # runs per cell (on the first pretraining; the 1-demo subtask-local column is Table 2's FIST)
    skill_steps_demos: 1     # the skill VAE gets finetune.skill_vae.epochs x this / demos epochs: 10 demos get
                             # 50 epochs (FIST's setting), the same optimiser steps as 500 epochs of one demo
  unseen: [MW-BB-TB-SC, MW-SC-BB-K, SC-LS-K-MW]  # in no play demo: a canonical set play lacks, and two
                             # non-canonical orders the expert performs; read by earlier choices: development protocol
  sensitivity:               # on the development protocol, where thresholds are chosen
    tasks: [task2, task4]    # task2 fixed before any result was seen (the paper's best Switch task); task4 added
                             # after task2 showed no success at any setting: there the sweep can show an edge
    alpha_scales: [0.25, 0.5, 1.0, 2.0, 4.0]  # alpha = scale x the calibrated mean error (switch.auto_scale)
    cls_thresholds: [0.1, 0.3, 0.5, 0.7, 0.9]
  lookup:
    agents: [gcbc, fist]     # plus the declared Switch variant
  probe:
    trials: 10               # the closed-loop probe of every task on run 0's models (lit-switch probe; its own
                             # development-stream episodes); 0 = none
  start:
    sigmas: [0.0, 0.02, 0.05, 0.1]  # success against sigma: episodes from the demo's first state + N(0, sigma^2) on
                             # the arm (evaluate.start=demo), every agent and task (test protocol)
    replay_max: 0.25         # the demo-centred Tables 2-5 use the smallest sigma at which replay succeeds in at
                             # most this share on every task, measured on the development protocol
  cpus: 1                    # CPUs each job asks Ray for; its env processes (evaluate.workers) and a pretraining's
                             # side-by-side fits (workers) are sized to what it gets
  gpus: 0                    # GPUs each job asks Ray for (with trainer.accelerator=gpu)
