# The paper's ablation, M0..M4 end to end (experiments/paper_ablation/README.md):
#   python -m experiments.paper_ablation.run study_dir=outputs/paper_ablation \
#       [models=[m4]] [stages=[pick,report]] [study.steps=3000] [key=value ...]
# The recipe below is the CPU preset that produced qualifying M4s before (README, Results).
defaults:
  - _self_
  - override hydra/job_logging: stdout  # no log file: the study prints what it runs
study_dir: ???        # the study's folder (relative to the working directory)
models: [m0, m1, m2, m3, m4]  # the models the stages work on; the report shows every one
stages: [collect, train, pick, open_loop, closed_loop, report]
data_dir: null        # the episodes; null: STUDY/data, collected by the collect stage
# Results made by hand, used as they are: nothing is trained, evaluated or overwritten for them.
given:
  runs: {}            # model: run folder or checkpoint, e.g. +given.runs.m2=runs/m2_cpu_ft
  open_loop: {}       # model: open-loop JSON (chauffeurnet.training.open_loop's)
  closed_loop: {}     # model: [evaluation folders]
  references: {}      # reference planner's name: [evaluation folders], e.g. the BC clone's

study:
  # collect: expert episodes from conf/collect.yaml's base seed. Against its mix this one has
  # 4x the nudge and 4x the recovery episodes, the proportions of data/ablation_v5 on which the
  # qualifying M4s were trained: the nudge's waits behind the parked car and the curved
  # recovery road are where models fail. (The paper trains on 30 million real-world examples.)
  mix: {highway: 1, merge: 1, roundabout: 1, signalized-intersection: 2, curvy-road: 2,
        nudge: 8, slow-car: 2, recovery: 4}
  episodes: 448       # about 45 k frames at 5 Hz
  collect_workers: 2

  # train: one Hydra multirun of chauffeurnet.train over the models (resume=true)
  steps: 12000        # a 9,000-step M4 from scratch recovered 17 of 20
  val_every: 500
  val_batches: 20
  batch_size: 16
  threads: 1          # torch threads per training job
  precision: auto     # bf16 where the device has it natively (training/precision.py), else fp32
  train_jobs: 2       # runs at once (Hydra's joblib launcher when > 1): on 2 cores two
                      # one-thread jobs make more steps than one job on two threads
  data_workers: 1     # DataLoader workers per training job
  device: cpu         # of training: cpu | cuda | cuda:N | auto
  seed: 0             # also splits the episodes into training and validation
  # The paper weights perturbed examples' imitation losses 1/10; at our compute 1.0 recovers
  # more (over seeds 0..59 a fine-tuned M4 recovered in 97 % against 90 % at 0.1). M0 has no
  # perturbed examples.
  perturbed_imitation_weight: 1.0
  ema_decay: 0.998    # plan and validate with the weights' moving average; null: off
  snapshot_every: 1500  # kept snapshots/step_N.pt, the candidates of the closed-loop pick
  train_overrides: []   # further Hydra overrides of every run, e.g. '["model=paper"]'
  # per model: further overrides of its run. M4's plans are tracked at a 0.6 s look-ahead, the
  # others at the controller's 0.4 s, each tuned on seeds 100..119 (README, Results); the
  # checkpoint carries it, so its pick and evaluations use it.
  model_train_overrides:
    m4: [+evaluation.controller.lookahead_time_s=0.6]

  # pick: the last pick_last snapshots of each run in closed loop on nudge and recovery seeds
  # pick_seed_offset.. (pick_episodes each), disjoint from the evaluation seeds
  pick_last: 3        # 0: no pick, each model is its best.pt (the lowest validation loss)
  pick_episodes: 20
  pick_seed_offset: 100

  # closed loop: chauffeurnet.evaluate of each model (seeds 0..)
  eval_episodes: 20   # of each of the paper's scenarios (Figure 7)
  rest_episodes: 20   # of each other scenario; 0: skip them
  # further Hydra overrides of the models' closed-loop runs (not the references'), of every
  # model and per model; their rollout.* ones apply to the models' picks too
  eval_overrides: []
  # e.g. '+study.model_eval_overrides.m4=["+rollout.controller.min_lookahead_m=2.0"]'
  model_eval_overrides: {}
  eval_workers: 2
  eval_device: cpu    # of the closed-loop planner: cpu | cuda | cuda:N
  videos: 1           # GIFs of the first seeds of each scenario
  evaluate_references: false  # also roll out the expert and constant velocity

hydra:
  run:
    dir: ${study_dir}  # nothing of Hydra's is written there but the folder itself
  output_subdir: null
  job:
    chdir: false
