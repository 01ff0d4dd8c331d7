# The policy problem (problems/mjcf_policy, docs/policies.md): a linear or MLP policy on any MJCF model.
# For your robot set model, observation, actions, reward, healthy, frame_skip and reset_noise
# (docs/policies.md#a-new-robot); as it stands it is halfcheetah, every key stated there.
defaults:
  - halfcheetah
  - _self_
