# @package _global_
# One GPU at the paper's resolution: python -m chauffeurnet.train hardware=gpu [experiment=m4]
# (under torchrun for several GPUs; batch_size is per process). The 400 x 400 input at 0.2 m/px
# with a stride-8 heatmap (50 x 50, the same AgentRNN cost as the cpu preset), bf16 autocast
# where the GPU has it natively (Ampere and later; fp32 on older ones),
# and enough loader workers to keep a GPU fed: one worker renders ~170 samples/s at the cpu
# preset on this project's CPU (experiments/benchmarks/loader_speed.py), and the paper preset
# has 4x the pixels.
defaults:
  - override /raster: paper
  - override /model: paper
device: auto
batch_size: 64
precision: auto
threads: 0
steps: 20000
val_every: 1000
data:
  workers: 8
