# @package _global_
# M3: M2 with less imitation
defaults:
  - m2
experiment_name: m3
loss:
  w_imit: 0.5
