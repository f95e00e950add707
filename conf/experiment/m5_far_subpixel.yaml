# @package _global_
# m5_far with the sub-cell offset's loss weighted 3 times (beyond the paper, which gives no
# per-term weights): m5_far6's plans run 0.1-0.25 m outside the expert's in bends by the
# controller's look-ahead and 2 s, in cells of 1.6 m, so that in closed loop it settles 0.3-0.9 m
# outside a curve's centre (experiments/diagnostics/waypoint_bias.py); within a cell only the
# offset head places a waypoint. Meant for fine-tuning m5_far6's exported planner with both
# closed-loop rounds before it from step 0 and no new round.
defaults:
  - m5_far
experiment_name: m5_far_subpixel
loss:
  terms:
    subpixel: 3.0
aggregation:
  rounds: 0
