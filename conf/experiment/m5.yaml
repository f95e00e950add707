# @package _global_
# M5 (beyond the paper): M4 with closed-loop data aggregation (DAgger, Ross et al. 2011): two
# rounds in which the model drives training seeds and the expert labels the states it visits
defaults:
  - m4
experiment_name: m5
aggregation:
  rounds: 2
