# IPOP-CMA-ES (Auger & Hansen 2005): population doubles at every restart (docs/cmaes.md).
defaults:
  - /restarts_schema@_here_
  - cmaes@strategy          # the inner strategy is the cmaes preset (sigma0, options, noise handling, ...)
  - _self_

_target_: evoframework.strategies.restarts.Restarts
regime: ipop
population_size: null     # first run's population; null = the inner strategy's default
incpopsize: 2             # population factor per (large) restart
max_restarts: 9           # restarts after the first run (BIPOP: large ones)
max_evaluations: null     # whole-run evaluation budget, null = none
strategy:                 # the inner strategy, built anew at each restart: strategy=cmaes's keys (strategy.strategy.sigma0=...)
  _partial_: true
