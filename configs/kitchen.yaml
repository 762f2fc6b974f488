# The world every episode runs in: play demos, target demos and evaluation (kitchen/reset.py).
kitchen:
  reset:
    arm_std: 0.1   # std (rad) of the Gaussian noise on the 7 arm joints at every reset, seeded by the
                   # episode seed (clipped to the joint limits); 0 = FrankaKitchen-v1's fixed reset, from
                   # which an open-loop replay of a demo repeats it (docs/data.md, "The perturbed reset")
