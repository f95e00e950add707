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
# RolloutConfig (chauffeurnet/evaluation/rollout.py) holds the defaults and says what each field
# is; a field left null here takes its default, e.g. rollout.warmup_s=6.0 sets one.
rollout:
  warmup_s: null
  simulation_hz: null
  plan_dt_s: null
  t_pose_s: null
  t_scene_s: null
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
