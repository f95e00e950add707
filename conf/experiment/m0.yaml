# @package _global_
# M0: imitation with past motion dropout (the paper's Table 3)
experiment_name: m0
loss:
  w_imit: 1.0
  w_env: 0.0
  imitation_dropout_p: 0.0
data:
  perturb_prob: 0.0
