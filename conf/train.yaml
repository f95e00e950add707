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
# gives the field, e.g. +evaluation.controller.lookahead_time_s=0.6 (ControllerConfig's fields).
evaluation: {}
experiment_name: default
hydra:
  run:
    dir: outputs/train/${experiment_name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/train/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${experiment_name}
