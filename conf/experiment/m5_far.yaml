# @package _global_
# m5_lights seeing 115 m ahead instead of 64 m (beyond the paper, whose raster shows 64 m):
# raster and model preset cpu_far (200 x 328 px at 0.4 m/px, one more FeatureNet level). A pass
# of a parked car into the oncoming lane needs 100-125 m of it clear, and the expert decides on
# all of it. Started from a cpu-preset model by chauffeurnet.training.widen (same pixels, rows
# added ahead) and fine-tuned: see experiments/far_view/train.sh.
defaults:
  - m5_lights
  - override /raster: cpu_far
  - override /model: cpu_far
experiment_name: m5_far
