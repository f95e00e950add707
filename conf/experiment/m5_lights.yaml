# @package _global_
# m5_waits leaving out the frames whose red light turns green within the label horizon (beyond
# the paper). At a red light the input shows the light red over the last T_scene = 1 s and
# nothing of when it will change, while the expert moves off the moment it turns green: the
# last 2 s of each wait carry futures that the input cannot foresee (336 of 37,807 frames of
# data/interactive). The headline model's last stage (experiments/headline/train.sh); it is
# evaluated with the controller's standstill hold, which is what stops the creep over red lines,
# and its look-ahead past a plan's end along the last heading, which keeps stops straight
# (experiments/results/interactive/README.md).
defaults:
  - m5_waits
experiment_name: m5_lights
data:
  drop_light_releases: true
