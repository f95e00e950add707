# python -m chauffeurnet.collect [key=value ...]
# Scenario mix: weights (any positive numbers); `episodes` is split over them.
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
# Seeds 0..19 are the evaluation suite's variations: training data starts well above them.
base_seed: 1000
# Per-scenario config overrides passed to gymnasium.make, e.g. env_config.highway.vehicles_count=30
env_config: {}
max_steps: 200  # policy steps (0.2 s) per episode at most
out_dir: data/episodes
workers: 2
progress: true
