# python -m chauffeurnet.collect [key=value ...]
# Scenario mix: weights (any positive numbers); `episodes` is split over them.
# mix={nudge:2,recovery:1} on the command line replaces it; mix.nudge=4 changes one weight.
mix:
  highway: 1
  merge: 1
  roundabout: 1
  signalized-intersection: 2
  curvy-road: 1
  nudge: 2
  slow-car: 1
  recovery: 1
episodes: 40
# Every scenario's seeds base_seed .. base_seed + n - 1 must lie within the training seeds
# 1000..9999 (chauffeurnet/seeds.py): evaluation, tuning and held-out seeds are refused.
base_seed: 1000
# Per-scenario config overrides passed to gymnasium.make, e.g. env_config.highway.vehicles_count=30
env_config: {}
max_steps: 200  # policy steps (0.2 s) per episode at most
out_dir: data/episodes
workers: 2
# Over machines: python -m chauffeurnet.collect -m shard=0,1,2,3 shards=4 hydra/launcher=slurm
# collects every shards-th job from the shard-th on; the same command without shards then
# collects nothing more and writes manifest.json of the whole folder.
shard: 0
shards: 1
progress: true
