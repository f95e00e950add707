# @package _global_
# M2: M1 + environment losses
defaults:
  - m1
experiment_name: m2
loss:
  w_env: 1.0
