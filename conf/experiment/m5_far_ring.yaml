# @package _global_
# m5_far with a closed-loop round on our roundabout (beyond the paper): m5_far4 now and then
# edges its nose into the ring while a car comes round, stops there and is hit, a state the
# expert's drives never visit; beside it merge-v0 (where it stands at an angle to its lane past
# the ramp's end), two oncoming cars at the parked car and both recoveries. Meant for
# fine-tuning m5_far4's exported planner (init_from its planner.pt) with m5_far5's round on
# m5_far4's drives included from step 0 (DAgger's union of rounds), rolled out with the
# headline's controller settings, which the round's planner carries.
defaults:
  - m5_far
experiment_name: m5_far_ring
aggregation:
  rounds: 1
  rollouts: 36
  base_seed: 5700
  mix: {roundabout: 2, nudge: 0, recovery: 1, slow-car: 0, signalized-intersection: 0,
        curvy-road: 0, stock/highway-v0: 0, stock/merge-v0: 1, stock/roundabout-v0: 0,
        stock/intersection-v1: 0, dense-highway: 0, nudge-two-oncoming: 1,
        busy-intersection: 0, hard-recovery: 1}
