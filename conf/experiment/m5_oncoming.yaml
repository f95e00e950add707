# @package _global_
# m5_lights with one more closed-loop round weighted to traffic that comes towards the ego
# (beyond the paper): nudge with one and with two oncoming cars, where the planner pulls out
# around the parked car while an oncoming car it can see is 30-40 m away, and the expert,
# forked from there, waits or aborts back behind the parked car. Meant for fine-tuning
# m5_lights (init_from its last.pt, aggregation.include the m5 round), rolled out with the
# headline model's controller settings (+evaluation=headline), which the round's planner
# carries.
defaults:
  - m5_lights
experiment_name: m5_oncoming
aggregation:
  rounds: 1
  mix: {nudge: 3, recovery: 1, slow-car: 0, signalized-intersection: 1, curvy-road: 0,
        stock/highway-v0: 1, stock/merge-v0: 0, stock/roundabout-v0: 0,
        stock/intersection-v1: 0, dense-highway: 0, nudge-two-oncoming: 6,
        busy-intersection: 1, hard-recovery: 0}
