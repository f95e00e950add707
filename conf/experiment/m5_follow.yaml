# @package _global_
# m5_lights with one more closed-loop round on highway-env's highway and merge and our dense
# highway (beyond the paper): the expert keeps a 1.8 s time gap, so its data at speed holds
# almost no frame within 30 m of a leader, and the planner, once a slower car cuts in 20-25 m
# ahead, keeps its speed into it. Forked from there, the expert brakes. Meant for fine-tuning
# m5_lights (init_from its last.pt, aggregation.include the m5 round), rolled out with the
# headline's controller settings, which the round's planner carries.
defaults:
  - m5_lights
experiment_name: m5_follow
aggregation:
  rounds: 1
  rollouts: 20
  base_seed: 5400
  mix: {nudge: 0, recovery: 0, slow-car: 0, signalized-intersection: 0, curvy-road: 0,
        stock/highway-v0: 3, stock/merge-v0: 1, stock/roundabout-v0: 0,
        stock/intersection-v1: 0, dense-highway: 1, nudge-two-oncoming: 0,
        busy-intersection: 0, hard-recovery: 0}
