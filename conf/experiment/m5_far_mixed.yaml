# @package _global_
# m5_far with a second round of closed-loop aggregation on m5_far4's own drives (DAgger's next
# round, beyond the paper): the parked car with one and two oncoming cars, where m5_far4 still
# pulls out in front of the second car now and then, and beside it the scenarios that slipped
# along the m5_far chain while only the parked car's data was added (highway-env's merge and
# intersection, recovery from an offset). Meant for fine-tuning m5_far4's exported planner
# (init_from its planner.pt: the training heads start afresh), rolled out with the headline's
# controller settings, which the round's planner carries.
defaults:
  - m5_far
experiment_name: m5_far_mixed
aggregation:
  rounds: 1
  rollouts: 36
  base_seed: 5600
  mix: {nudge: 1, recovery: 1, slow-car: 0, signalized-intersection: 0, curvy-road: 0,
        stock/highway-v0: 0, stock/merge-v0: 1, stock/roundabout-v0: 0,
        stock/intersection-v1: 1, dense-highway: 0, nudge-two-oncoming: 2,
        busy-intersection: 0, hard-recovery: 0}
