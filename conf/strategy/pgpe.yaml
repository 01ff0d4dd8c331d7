# PGPE with ClipUp (docs/es.md): Sehnke et al. 2010 (symmetric sampling, centre and per-parameter stdev
# learning) with Toklu, Liskowski & Srivastava 2020, "ClipUp: a simple and powerful optimizer for
# distribution-based policy evolution" (PPSN XVI, arXiv:2008.02387): centred ranks, ClipUp with a step size of
# half the maximum speed (Section 4). The values are those of the paper's Humanoid set-up as EvoTorch's PGPE
# example states them (popsize 200, max_speed 0.015, center_learning_rate 0.0075, stdev_learning_rate 0.1,
# radius_init 0.27); stdev_max_change 0.2 is EvoTorch's default. Every key is a PGPE argument.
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
  step_size: 0.0075        # max_speed / 2 (the paper's rule)
  momentum: 0.9
