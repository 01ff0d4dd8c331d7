# PGPE with ClipUp (docs/es.md): Sehnke et al. 2010 (symmetric sampling, centre and per-parameter stdev
# learning) with Toklu, Liskowski & Srivastava 2020, "ClipUp: a simple and powerful optimizer for
# distribution-based policy evolution" (PPSN XVI, arXiv:2008.02387): centred ranks, ClipUp with a step size of
# half the maximum speed as its rule of thumb. The values are those of the Humanoid-v4 example in the README of
# EvoTorch, the ClipUp authors' library (PGPE: popsize 200, center_learning_rate 0.01125, stdev_learning_rate
# 0.1, max_speed 0.015, radius_init 0.27); stdev_max_change 0.2 is EvoTorch's default. Every key is a PGPE
# argument.
defaults:
  - /pgpe_schema@_here_
  - _self_

_target_: evoframework.strategies.es.PGPE
population_size: 200       # even: 100 symmetric pairs
stdev_init: null           # the initial stdev of every gene (genome units), or null and radius_init:
radius_init: 0.27          # ... the norm of the stdev vector, stdev = radius / sqrt(d)
stdev_learning_rate: 0.1
stdev_max_change: 0.2      # each stdev changes by at most 20 % per generation
x0: null                   # null = centre of the bounds | random | [v1, ...] | {gene: value}
optimizer:
  _target_: evoframework.strategies.es.ClipUp
  max_speed: 0.015         # the centre's velocity is clipped to this norm
  step_size: 0.01125       # center_learning_rate (the paper's rule of thumb would be max_speed / 2)
  momentum: 0.9
