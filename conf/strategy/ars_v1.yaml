# ARS V1 (docs/es.md): no observation normalisation (Mania et al. 2018, Algorithm 1, V1). Everything else
# as ars; V1-t: strategy.top_directions=b with b < population_size / 2.
defaults:
  - ars
  - _self_

version: 1
