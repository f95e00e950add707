# python -m chauffeurnet.baselines.carracing collect|train|dagger|evaluate [key=value ...]
# The end-to-end behavioural-cloning baseline on Gymnasium's CarRacing-v3 (pip install -e .[carracing]).
command: ???  # set by the first argument: collect, train, dagger or evaluate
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
  init_checkpoint: null  # a checkpoint to continue training from (warm start); null: from scratch
  # Not the baseline: true crops the frame from the bottom, keeping the status bar (speed) and
  # losing the 12 farthest rows ahead, to measure what the missing speed costs
  # (experiments/results/carracing/).
  # DAgger keeps the crop of the clone it continues.
  keep_status_bar: false
  checkpoint: data/carracing/bc.pt

# DAgger: the clone drives new tracks (the expert's key played with chance beta per step), the
# expert labels every frame, the pairs join the previous data and the clone is retrained.
# Iteration 0 is the collect + train output above. Resumes from out_dir/state.json.
dagger:
  iterations: 4
  episodes_per_iteration: 20
  base_seed: 1000  # rollout tracks 1000.. (disjoint from collect's and evaluate's seeds)
  beta_initial: 0.5  # iteration i plays the expert with chance beta_initial * beta_decay^(i-1)
  beta_decay: 0.5
  epochs: 5  # per iteration
  warm_start: true  # each iteration continues training the previous clone
  accelerate_drop: ${train.accelerate_drop}
  braking_repeat: ${train.braking_repeat}
  max_steps: null  # per rollout; null is CarRacing's 1000
  init_data: ${collect.out}
  init_checkpoint: ${train.checkpoint}
  out_dir: data/carracing/dagger
  checkpoint: data/carracing/bc_dagger.pt  # the latest iteration's clone

evaluate:
  driver: clone  # clone | expert
  checkpoint: ${train.checkpoint}
  # Unseen tracks: far from the training seeds.
  base_seed: 10000
  episodes: 20
  video: null  # e.g. experiments/results/carracing/clone_lap.gif
  report: null  # e.g. experiments/results/carracing/clone_eval.json
