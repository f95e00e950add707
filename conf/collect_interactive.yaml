# python -m chauffeurnet.collect --config-name collect_interactive [key=value ...]
# conf/collect.yaml's mix with, beside it, the traffic that moves across and towards the ego:
# highway-env's own envs with their stock traffic (our expert as the ego, driven as the
# evaluation drives them: chauffeurnet/stock_envs.py) and the harder variants of ours, on
# training seeds (the generalization suite evaluates the same kinds on held-out seeds 10000..).
defaults:
  - collect
  - _self_
mix:
  stock/highway-v0: 2
  stock/merge-v0: 1
  stock/roundabout-v0: 1
  stock/intersection-v1: 2
  dense-highway: 1
  nudge-two-oncoming: 2
  busy-intersection: 1  # the slowest to simulate: about a minute an episode
  hard-recovery: 1
episodes: 336  # 16 per unit of weight, as conf/collect.yaml's 160: its episodes are these' first
out_dir: data/interactive
