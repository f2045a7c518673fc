# Sweep jobs in parallel local processes (Hydra's joblib launcher): plasticrl -m hydra/launcher=local ...
# Each job's kernels use `threads` numba threads; set threads=1 when n_jobs equals the number of cores.
defaults:
  - joblib
  - _self_
n_jobs: 2
