dir: data/episodes
extra_dirs: []             # more collection folders read beside dir (split with it by file name)
val_fraction: 0.15
workers: 1                 # DataLoader worker processes
perturb_prob: 0.0          # share of training samples perturbed (M1..M4: 0.5, our choice)
perturbed_imitation_weight: 0.1
past_dropout_prob: 0.5
rotation_max_deg: 25.0
stationary_speed_mps: 0.5
stationary_keep_fraction: 0.1
drop_light_releases: false   # leave out frames whose red light turns green within the horizon
perturbation:
  max_offset_m: 0.5
  max_heading_rad: 1.0471975511965976   # pi/3
  max_curvature_per_m: 0.2
  attempts: 5
  min_speed_mps: 2.0
  rejoin_s: 1.0       # the fit rejoins the log 1 s ahead (null: at the last future pose); perturb.py
  small_share: 0.0    # share of draws from the small range instead (lateral only, a few degrees)
  small_max_lateral_m: 1.0
  small_max_heading_rad: 0.08726646259971647   # 5 degrees
