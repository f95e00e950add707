# python -m chauffeurnet.train [experiment=m4] [key=value ...]
defaults:
  - raster: cpu
  - model: cpu
  - loss: default
  - data: default
  - optim: adamw
  - _self_
  - hardware: null   # hardware=gpu: the paper's 400 x 400 on one GPU
  - experiment: null

seed: 0
device: auto          # auto | cpu | cuda | cuda:N
steps: 4000           # optimiser steps
batch_size: 16
val_every: 500        # steps between validations (and `last` checkpoints)
val_batches: 20       # batches of each validation set (clean, perturbed) per validation
log_every: 20
out_dir: runs/${experiment_name}
resume: false         # continue from out_dir/last.pt
overwrite: false      # start afresh over a run in out_dir (else refused without resume)
stop_at_step: null    # stop early at this step (state saved); resume=true continues
init_from: null       # a checkpoint whose model weights start this run (fine-tuning)
ema_decay: null       # e.g. 0.998: validate, plan and save the weights' moving average
snapshot_every: null  # also keep snapshots/step_N.pt (weights only) every N steps (a multiple of val_every)
threads: 0            # torch intra-op threads; 0 = torch's default
precision: auto       # auto | fp32 | bf16 (autocast of the forward pass; losses stay fp32);
                      # auto: bf16 where the device has it natively (AMX, AVX512-BF16, CUDA)
progress: true
# Settings a checkpoint of this run is evaluated under unless the evaluation's command line
# gives the field, e.g. +evaluation.controller.lookahead_time_s=0.6 (ControllerConfig's fields),
# or a file of them in conf/evaluation/: +evaluation=headline.
evaluation: {}
# Closed-loop data aggregation (chauffeurnet/training/aggregation_rounds.py; experiment=m5):
# training pauses `rounds` times at equal step intervals; each pause rolls the model out on
# training seeds, forks the simulation every fork_every_s of its drive and lets the expert drive
# on from there; those labelled episodes (out_dir/aggregated/round_N) join the training set.
aggregation:
  rounds: 0             # 0: off (M0..M4)
  rollouts: 48          # planner rollouts per round, split over the mix by weight
  # the generalization suite's kinds of traffic beside the paper's scenarios (training seeds)
  mix: {nudge: 2, recovery: 1, slow-car: 1, signalized-intersection: 2, curvy-road: 1,
        stock/highway-v0: 2, stock/merge-v0: 1, stock/roundabout-v0: 1,
        stock/intersection-v1: 2, dense-highway: 1, nudge-two-oncoming: 2,
        busy-intersection: 2, hard-recovery: 1}
  base_seed: 5000       # round r: each scenario's seeds from base_seed + r * rollouts
  fork_every_s: 1.0     # of the planner's drive between forks
  samples_per_fork: 1   # frames from the fork on that are samples (the expert drives N + this - 1)
  share: null           # share of training samples from aggregated episodes; null: as many as
                        # they hold (DAgger's plain union)
  include: []           # complete rounds (runs' aggregated/round_N) of earlier runs, e.g. of
                        # the run init_from fine-tunes: they join the training set from step 0
  workers: 1            # rollout processes
  device: cpu           # of the rolled-out planner
experiment_name: default
hydra:
  run:
    dir: outputs/train/${experiment_name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/train/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${experiment_name}
