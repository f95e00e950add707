planner: runs/m2_cpu/best.pt
scenarios:
- curvy-road
- highway
- merge
- signalized-intersection
- roundabout
episodes: 5
seed_offset: 0
workers: 1
videos: 1
compare_to_expert: false
device: cpu
out_dir: experiments/results/suite/m2_cpu_rest
progress: false
rollout:
  warmup_s: 8.0
  simulation_hz: 10
  plan_dt_s: 0.2
  t_pose_s: 8.0
  t_scene_s: 1.0
  env_config: {}
