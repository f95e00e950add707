# @package _global_
# m5 with every standing frame of the expert kept (beyond the paper). The paper filtered long
# stationary stretches out of its logs; in simulation the expert stands only while something
# holds it (a red light, a gap it waits for, the car ahead), and thinning those waits to a tenth
# leaves the last moments of each wait, whose futures move and which are never thinned, at half
# the slow frames or more (experiments/diagnostics/standing_frames.py): the planner learns that
# a wait ends within its horizon and creeps over red lines and out into oncoming traffic.
# The headline model's last stage fine-tunes m5 with it (experiments/headline/train.sh).
defaults:
  - m5
experiment_name: m5_waits
data:
  stationary_keep_fraction: 1.0
