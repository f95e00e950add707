# python -m chauffeurnet.evaluate planner=expert|constant-velocity|PATH.pt [suite=generalization]
#   [scenarios=[nudge,slow-car]] [episodes=N] [seed_offset=K]
# The suite (conf/suite/) sets scenarios, episodes and seed_offset; the command line overrides
# them. Each scenario runs seeds seed_offset .. seed_offset + episodes - 1 (0..19 are the
# standard variations; chauffeurnet.seeds names the ranges).
defaults:
  - suite: paper
  - _self_
planner: expert
workers: 2            # processes
videos: 1             # GIFs of the first N seeds of each scenario
compare_to_expert: true   # also roll out the expert on each seed for progress_vs_expert
# or read the expert's progress from the folder of an expert evaluation on the same seeds and
# rollout settings (each planner's run then takes about half the time)
expert_reference: null
device: cpu
threads: 1            # torch CPU threads per process (at batch 1 more only add overhead)
# Under -m (a sweep), out_dir is the sweep's root and each job writes into out_dir/<job number>;
# python -m chauffeurnet.evaluate_merge out_dir joins the parts (README, Evaluate on a cluster).
out_dir: outputs/evaluate/${now:%Y-%m-%d_%H-%M-%S}
shard: 0              # run every shards-th (scenario, seed) job from this one on: 0 .. shards - 1
shards: 1
progress: true
rollout:
  warmup_s: 8.0       # the expert drives first (the paper's max(T_pose, T_scene))
  simulation_hz: 10   # the controller runs at this rate; the planner replans every plan_dt_s
  plan_dt_s: 0.2
  t_pose_s: 8.0
  t_scene_s: 1.0
  env_config: {}      # passed to every scenario's gymnasium.make config
  # Plan-tracking controller: ControllerConfig's fields (chauffeurnet/planning/controller.py),
  # its defaults where empty, e.g. +rollout.controller.lookahead_time_s=0.6
  controller: {}
hydra:
  run:
    dir: ${out_dir}
  sweep:
    dir: ${out_dir}
    subdir: ${hydra.job.num}
