"""Laser one-drag grasp instructions (Shintani et al. 2021): drag point groups, grasp poses, evaluation."""
