# @package _global_
# m5_far with half of its perturbations small (beyond the paper): a lateral offset alone of up to
# 1 m and a heading of up to 5 degrees (chauffeurnet/data/perturb.py). m5_far4 and m5_far6, set
# off a curve's centre, plan their first waypoints further out and drift outwards by 0.1-0.9 m
# over a few seconds; the paper's jitter, up to 60 degrees, seldom shows such states. Meant for
# fine-tuning m5_far6's exported planner with both closed-loop rounds before it from step 0 and
# no new round.
defaults:
  - m5_far
experiment_name: m5_far_small
data:
  perturbation:
    small_share: 0.5
aggregation:
  rounds: 0
