lr: 1.0e-3
weight_decay: 1.0e-4
warmup_steps: 200
min_lr_ratio: 0.05       # cosine decay to lr * min_lr_ratio
grad_clip_norm: 5.0
