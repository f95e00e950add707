scenarios:
- recovery
episodes: 40
seed_offset: 100
planner: runs/soup678/planner.pt
workers: 2
videos: 0
compare_to_expert: false
expert_reference: null
device: cpu
threads: 1
out_dir: runs/soup678_tuning/recovery
shard: 0
shards: 1
progress: false
rollout:
  warmup_s: null
  simulation_hz: null
  plan_dt_s: null
  t_pose_s: null
  t_scene_s: null
  env_config: {}
  controller: {}
