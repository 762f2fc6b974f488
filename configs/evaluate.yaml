# lit-switch evaluate (and the evaluation callback of finetune): seeded FrankaKitchen-v1 episodes
# of the target's 4 subtasks with each agent, 95% intervals, logged to MLflow.
agents: [replay, nn, bc, gcbc, fist, switch_cls, switch_vae, switch_oldvae]  # rows of the table (replay: the demo's actions open loop; nn: the demo's action at the nearest demo state)
seeds: 20                # evaluation episodes per agent (the paper's "20 seeds")
video: 0                 # render the first N episodes of each agent to MP4 in the evaluation run (evaluation/videos/);
                         # offscreen MuJoCo: ~1-1.5 frames/s at 320x240 on a CPU with osmesa; 0 = off, costs nothing
evaluate:
  seed: 0                # seed of the episode seeds (disjoint from play and targets)
  stream: evaluation     # evaluation: the stream of lit-switch evaluate/finetune; before the test protocol existed
                         # choices were read on it too (EMA, the declared Switch: docs/protocol.md, "Protocol
                         # log"); make paper's final tables read the test protocol's episodes instead |
                         # development: the stream choices are made on (windows, budgets, thresholds, sigma), also the probe's
  start: reset           # reset: independent perturbed resets (kitchen.reset.arm_std) | demo: the demo's own first
                         # state + N(0, start_std^2) on the arm joints (the paper's shared fixed reset, at sigma 0)
  start_std: 0.02        # sigma (rad) of start=demo
  max_steps: 280         # episode horizon (the env's TimeLimit); an episode also ends when all 4 subtasks are done
  workers: 0             # env processes, each playing its blocks of episodes with its own copy of the agent; 0 = all cores, 1 = in this process
  block: 10              # episodes per block: the agent acts on one block at a time (one forward pass per block and step);
                         # the layout, and so every episode to the bit, does not depend on workers (evaluation/envs.py);
                         # at most ceil(seeds / block) processes work, so lower it to use more cores than that
  experiment: lit-switch-evaluate  # MLflow experiment of the evaluation runs
  alias: null            # registry alias of the models to use; null = the fine-tuned <task>-<demos>demo-s<seed> where registered, else registry.alias
  video_size: [320, 240] # width, height of the video frames
  traces: true           # per-episode traces (policy, score, retrieved index) as an MLflow artifact
  models:                # explicit model URIs (models:/lit-switch-gcbc/3) that override the alias, per role
    skills: null         # skill VAE whose q_psi and decoder act in fist / switch_* (fine-tuned unless finetune_skills=false)
    scan_vae: null       # skill VAE that scans the demo for switch_vae (the fine-tuned one)
    scan_oldvae: null    # skill VAE that scans the demo for switch_oldvae (the pretrained one)
    distance: null       # learned distance of the subgoal retrieval
    gcbc: null
    bc: null
    classifier: null     # f(s, g) of switch_cls
retrieval:
  metric: euclidean      # euclidean: on states normalised with GCBC's statistics | learned: d = ||h(s) - h(s')||^2 (App. A.2, the paper's);
                         # euclidean by default: more precise on held-out demos (scripts/check_pretrained.py, docs/training.md)
  horizon: ${skill_vae.horizon}  # the subgoal is the demo state H steps after the nearest one (clipped to the demo's end)
  window: null           # null: the nearest over the whole demo (the paper's) | W: over [last index, last index + W]
                         # only, so progress along the demo cannot jump back (not the paper's)
fist:
  replan_every: 2        # env steps between re-inferring z from q_psi (FIST's code: 2); 1 = every step
  sample_z: true         # z ~ q_psi(z | s, g) (FIST samples); false = its mean
switch:
  cls_threshold: 0.5     # switch_cls: skills when f(s, g) >= this
  cls_hysteresis: 0.1    # switch_cls_hyst: skills from f >= threshold + this, GCBC again from f < threshold - this (not the paper's)
  dwell: 10              # switch_cls_dwell: steps a policy holds after a change; the skill horizon H (not the paper's)
  stall: 0               # every switch: after N steps without progress along the demo, the other policy acts for H
                         # steps (not the paper's; the chain report's stall) | 0: off
  vae_stall: 20          # switch_vae_stall: Switch (VAE) with that hand-over after this many steps, whatever stall
                         # gives the others (the human world's development runs: docs/notes/imitation-log.md)
  alpha_vae: 1.5e-3      # switch_vae: the paper's fixed alpha (fine-tuned VAE), used when alpha_mode=fixed
  alpha_oldvae: 4.0e-3   # switch_oldvae: the paper's fixed alpha (pretrained VAE), used when alpha_mode=fixed
  alpha_mode: auto       # auto: alpha = auto_scale x the VAE's mean error on its own training windows | fixed: the paper's values
  auto_scale: 1.0        # auto mode: multiple of the mean per-window error ("set according to the average reconstruction loss during training", Sec. 2.4.2)
  auto_windows: 2048     # offline skill windows the pretrained VAE's mean is computed on (seeded); the fine-tuned VAE uses all the demo's windows
