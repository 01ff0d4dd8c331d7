# Separable CMA-ES (Ros & Hansen 2008): diagonal covariance, O(d) per sample (docs/cmaes.md).
defaults:
  - cmaes_schema
  - _self_

_target_: evoframework.strategies.cmaes.CMAES
population_size: null
sigma0: 0.3
x0: null
diagonal: true
bound_handler: transform
options: {}
