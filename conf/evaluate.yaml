# python -m chauffeurnet.evaluate planner=expert|constant-velocity|PATH.pt scenarios=[nudge,slow-car]
planner: expert
scenarios: [nudge, recovery, slow-car, signalized-intersection, curvy-road, highway, merge, roundabout]
episodes: 20          # variations per scenario: seeds seed_offset .. seed_offset + episodes - 1
seed_offset: 0        # added to every seed: 0..19 are the standard variations
workers: 2            # processes
videos: 1             # GIFs of the first N seeds of each scenario
compare_to_expert: true   # also roll out the expert on each seed for progress_vs_expert
device: cpu
threads: 1            # torch CPU threads per process (at batch 1 more only add overhead)
out_dir: outputs/evaluate/${now:%Y-%m-%d_%H-%M-%S}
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
