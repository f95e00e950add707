# @package hydra.launcher
# Parallel local sweeps: python -m chauffeurnet.train -m experiment=m0,m1,m2,m3,m4 hydra/launcher=local
# (needs the `sweep` extra: pip install -e .[sweep]). On 2 cores, n_jobs=1 trains one at a time.
defaults:
  - joblib
n_jobs: 1
