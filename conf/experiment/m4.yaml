# @package _global_
# M4: M2 with imitation dropout (p = 0.5)
defaults:
  - m2
experiment_name: m4
loss:
  imitation_dropout_p: 0.5
