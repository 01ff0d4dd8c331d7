# SNES, separable natural evolution strategies (docs/es.md): Schaul, Glasmachers & Schmidhuber 2011 (GECCO),
# with the default parameters of Wierstra et al. 2014, "Natural Evolution Strategies", JMLR 15, Table 1:
# lambda = 4 + floor(3 ln d), eta_mu = 1, eta_sigma = (3 + ln d) / (5 sqrt d), rank-based utilities.
# Every key is a SNES argument.
defaults:
  - /snes_schema@_here_
  - _self_

_target_: evoframework.strategies.es.SNES
population_size: null       # null = 4 + floor(3 ln d)
stdev_init: 1.0             # the initial stdev of every gene, genome units (Table 1 leaves it to the problem)
center_learning_rate: 1.0   # eta_mu
stdev_learning_rate: null   # null = (3 + ln d) / (5 sqrt d)
x0: null                    # null = centre of the bounds | random | [v1, ...] | {gene: value}
