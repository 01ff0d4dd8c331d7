"""Policy problems: a linear or MLP policy on any MJCF model, gymnasium's v5 locomotion tasks as presets."""

from .episodes import episode_seeds
from .outputs import load_policy
from .policy import Policy, forward
from .problem import MjcfPolicyProblem

__all__ = ["MjcfPolicyProblem", "Policy", "episode_seeds", "forward", "load_policy"]
