# python -m chauffeurnet.baselines.highway train|evaluate [key=value ...]
# The end-to-end behavioural-cloning baseline on highway-env: 84x84 grayscale top-down frames
# (our rasterizer's composite) -> one of 7 classes -> held (steering, acceleration) command.
command: ???  # set by the first argument: train or evaluate
threads: 1  # torch CPU threads: the machine is shared
progress: true

# Class <-> command mapping (chauffeurnet/baselines/highway_labels.py). Labels come from the
# expert's motion over the next 0.2 s frame; each threshold is half its command.
labels:
  steer_rad: 0.05  # left/right play +-0.05 rad (right-handed: + steers left)
  steer_threshold_rad: 0.025  # equivalent steering of the driven curvature
  accelerate_mps2: 1.5
  accelerate_threshold_mps2: 0.75
  max_brake_mps2: 6.0
  brake_power: 0.3  # a brake plays -0.3 * 6 = -1.8 m/s2
  brake_threshold_mps2: 0.9

train:
  episodes: data/episodes  # *.npz collected by python -m chauffeurnet.collect (seeds >= 1000)
  frame_stride: 1  # every k-th 0.2 s frame
  # Balancing: here coast dominates (highway-env has no drag: holding speed is coasting) and
  # accelerate is rarer than in CarRacing, so no accelerate sample is dropped by default.
  accelerate_drop: 0.0
  braking_repeat: 2  # every brake, left+brake, right+brake sample appears this many times
  train_fraction: 0.9  # first 90 % (episodes interleaved by seed) train, the rest validates
  epochs: 5
  batch_size: 64
  seed: 0
  checkpoint: data/baseline_highway/bc.pt

evaluate:
  checkpoint: ${train.checkpoint}
  scenarios: [nudge, recovery, slow-car]
  episodes: 20  # seeds seed_offset .. seed_offset + episodes - 1 (0..19: the standard variations)
  seed_offset: 0
  videos: 1
  out_dir: outputs/baseline_highway
