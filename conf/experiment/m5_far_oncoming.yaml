# @package _global_
# m5_far with one more closed-loop round on the parked car with oncoming cars only (beyond the
# paper): the planner that sees 115 m ahead still pulls out with an oncoming car 60-75 m away,
# where the expert, forked from there with room behind the parked car, aborts back into its
# lane. Meant for fine-tuning an m5_far run (init_from its last.pt, aggregation.include the m5
# round), rolled out with the headline's controller settings, which the round's planner carries.
defaults:
  - m5_far
experiment_name: m5_far_oncoming
aggregation:
  rounds: 1
  rollouts: 36
  base_seed: 5300
  mix: {nudge: 1, recovery: 0, slow-car: 0, signalized-intersection: 0, curvy-road: 0,
        stock/highway-v0: 0, stock/merge-v0: 0, stock/roundabout-v0: 0,
        stock/intersection-v1: 0, dense-highway: 0, nudge-two-oncoming: 2,
        busy-intersection: 0, hard-recovery: 0}
