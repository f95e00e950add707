# python -m chauffeurnet.aggregate run_dir=RUN round=N [key=value ...]
# Round N of a training run's closed-loop data aggregation (its aggregation settings, from its
# last.pt), into RUN/aggregated/round_N: what `python -m chauffeurnet.train` does between
# phases, run by hand, e.g. over a cluster while training waits at the round's step
# (stop_at_step), then resumed with resume=true:
#   python -m chauffeurnet.aggregate -m run_dir=RUN round=0 shard=0,1,2,3 shards=4 \
#       hydra/launcher=slurm
#   python -m chauffeurnet.aggregate run_dir=RUN round=0   # collects round.json of the shards
run_dir: ???
round: ???
shard: 0
shards: 1
workers: null   # rollout processes; null: the run's aggregation.workers
progress: true
hydra:
  output_subdir: null
  run:
    dir: outputs/aggregate/${now:%Y-%m-%d_%H-%M-%S}
