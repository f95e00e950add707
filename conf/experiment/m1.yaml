# @package _global_
# M1: M0 + trajectory perturbation
defaults:
  - m0
experiment_name: m1
data:
  perturb_prob: 0.5
