# python -m chauffeurnet.baselines.carracing collect|train|evaluate [key=value ...]
# The end-to-end behavioural-cloning baseline on Gymnasium's CarRacing-v3 (pip install -e .[carracing]).
command: ???  # set by the first argument: collect, train or evaluate
threads: 1  # torch CPU threads: the machine is shared
progress: true

collect:
  episodes: 20
  base_seed: 0  # training tracks are seeds base_seed .. base_seed + episodes - 1
  # Played keys are perturbed so that the data shows recoveries (recorded keys stay the
  # expert's): a key held for 1..noise_max_steps steps, started with this chance per step.
  noise_rate: 0.03
  noise_max_steps: 12
  out: data/carracing/demonstrations.pkl.gz

train:
  data: ${collect.out}
  # Balancing, found by trial: drop this fraction of the accelerate samples at random,
  # repeat every braking sample (brake, left+brake, right+brake) this many times in all.
  accelerate_drop: 0.5
  braking_repeat: 2
  train_fraction: 0.9  # first 90 % in time order train, the rest validates
  epochs: 20
  batch_size: 64
  seed: 0
  checkpoint: data/carracing/bc.pt

evaluate:
  driver: clone  # clone | expert
  checkpoint: ${train.checkpoint}
  # Unseen tracks: far from the training seeds.
  base_seed: 10000
  episodes: 20
  video: null  # e.g. experiments/results/carracing/clone_lap.gif
  report: null  # e.g. experiments/results/carracing/clone_eval.json
