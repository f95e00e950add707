# @package _global_
# m5_far with a closed-loop round on m5_far6's own drives at junctions (beyond the paper): on
# intersection-v1 m5_far6 now and then stands at the junction's entrance already angled into
# its turn, or noses in while a car crosses, and is hit; at our roundabout it edges into the
# ring with a car coming round. Beside them two oncoming cars and recovery. Meant for
# fine-tuning m5_far6's exported planner with the rounds before it (m5_far5's, m5_far6's)
# included from step 0 (DAgger's union of rounds).
defaults:
  - m5_far
experiment_name: m5_far_junction
aggregation:
  rounds: 1
  rollouts: 36
  base_seed: 5800
  mix: {roundabout: 2, nudge: 0, recovery: 1, slow-car: 0, signalized-intersection: 0,
        curvy-road: 0, stock/highway-v0: 0, stock/merge-v0: 0, stock/roundabout-v0: 0,
        stock/intersection-v1: 2, dense-highway: 0, nudge-two-oncoming: 1,
        busy-intersection: 0, hard-recovery: 0}
