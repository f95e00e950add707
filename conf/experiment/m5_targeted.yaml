# @package _global_
# M5 aimed at the encounters the planner fails most, traffic that moves towards or across it:
# one round whose rollouts are weighted to nudge with oncoming cars, the busy intersection and
# recovery; meant for fine-tuning an m5 run (init_from its last.pt, aggregation.include its
# rounds), so that the earlier rounds' states stay in the training set
defaults:
  - m5
experiment_name: m5_targeted
aggregation:
  rounds: 1
  mix: {nudge: 3, recovery: 2, slow-car: 0, signalized-intersection: 2, curvy-road: 0,
        stock/highway-v0: 1, stock/merge-v0: 0, stock/roundabout-v0: 0,
        stock/intersection-v1: 1, dense-highway: 0, nudge-two-oncoming: 4,
        busy-intersection: 4, hard-recovery: 1}
