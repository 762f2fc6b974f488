"""Trajectories: readers (generated, D4RL, Minari), generation, cropping, samplers, DataModule."""
