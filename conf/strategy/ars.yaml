# ARS V2 (docs/es.md): Mania, Guy & Recht 2018, "Simple random search of static linear policies is
# competitive for reinforcement learning", arXiv:1803.07055, Algorithm 1. The values are the defaults of the
# authors' code (modestyachts/ARS, code/ars.py: n_directions 8, deltas_used 8, step_size 0.02,
# delta_std 0.03, its HalfCheetah-v1 set-up); the per-task values (e.g. Humanoid: N = 230, b = 230,
# alpha = 0.02, nu = 0.0075) are in the paper's appendix table of hyperparameters. Every key is an ARS argument.
# V2 normalises the policy's observations: switch the policy problem's normaliser on (docs/es.md).
defaults:
  - /ars_schema@_here_
  - _self_

_target_: evoframework.strategies.es.ARS
population_size: 16      # 2N: N = 8 directions, each evaluated at +nu and -nu
top_directions: null     # b, the best directions used (null = all N: V1 / V2; b < N: V1-t / V2-t)
step_size: 0.02          # alpha
sigma: 0.03              # nu, genome units
version: 2               # 1 | 2 (recorded as the ars_version column; V2: the problem normalises observations)
x0: null                 # null = centre of the bounds (M = 0 for symmetric bounds) | random | [v1, ...] | {gene: value}
