# @package _global_
# The generalization suite: highway-env's own environments with their stock traffic, and harder
# variants of ours, on held-out seeds (chauffeurnet.seeds: 10000 and up, which no collection,
# training, pick or tuning uses). 50 episodes per scenario.
scenarios:
  - stock/highway-v0
  - stock/merge-v0
  - stock/roundabout-v0
  - stock/intersection-v1
  - dense-highway
  - nudge-two-oncoming
  - busy-intersection
  - hard-recovery
episodes: 50
seed_offset: 10000
