# OpenAI-ES (docs/es.md): Salimans et al. 2017, "Evolution Strategies as a Scalable Alternative to
# Reinforcement Learning", arXiv:1703.03864 -- Section 2: mirrored sampling, rank-based fitness shaping,
# weight decay; Adam on the gradient estimate with L2 weight decay. The values are the paper's MuJoCo settings as its
# reference code ships them (openai/evolution-strategies-starter, configurations/humanoid.json:
# noise_stdev 0.02, Adam stepsize 0.01, l2coeff 0.005, return_proc_mode centered_rank). Every key is an
# OpenAIES argument.
defaults:
  - /openai_es_schema@_here_
  - _self_

_target_: evoframework.strategies.es.OpenAIES
population_size: 200     # even: 100 mirrored pairs (the paper's humanoid used 10,000 episodes per batch on
                         # 1,440 cores; 200 is EvoTorch's and evosax's usual size on one machine)
sigma: 0.02              # noise stdev, genome units (noise_stdev)
weight_decay: 0.005      # L2 coefficient added to the loss gradient (l2coeff)
fitness_shaping: centered_rank  # centered_rank | none
x0: null                 # null = centre of the bounds | random | [v1, ...] | {gene: value}
optimizer:
  _target_: evoframework.strategies.es.Adam
  learning_rate: 0.01    # stepsize
  beta1: 0.9             # Kingma & Ba 2015, Algorithm 1's defaults (the reference code's too)
  beta2: 0.999
  epsilon: 1.0e-08
