# @package _global_
# m5_waits leaving out the frames whose red light turns green within the label horizon (beyond
# the paper). At a red light the input shows the light red over the last T_scene = 1 s and
# nothing of when it will change; the expert moves off the moment it turns green, so the frames
# of the last 2 s of each wait carry futures that move while the input says red. Kept, they
# teach the planner that a wait at a red light may end any moment: it creeps towards the line
# and, after standing long enough, drives over it on red.
defaults:
  - m5_waits
experiment_name: m5_lights
data:
  drop_light_releases: true
