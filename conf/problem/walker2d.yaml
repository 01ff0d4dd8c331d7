# gymnasium's Walker2d-v5, exactly (its model, observation, reward, termination, reset noise;
# tests/test_policy_gymnasium.py): a linear policy on running-normalised observations (ARS V2). See docs/policies.md.
defaults:
  - halfcheetah
  - _self_

model: pkg://evoframework.problems.mjcf_policy/assets/walker2d_v5.xml
node_name: walker2d_policy
frame_skip: 4            # physics steps (timestep 0.002 s) per action: dt = 0.008 s
# qpos[1:] and qvel clipped to [-10, 10], as gymnasium's observation
observation:
  - states: [rootz/position, rooty/position, thigh_joint/position, leg_joint/position, foot_joint/position,
             thigh_left_joint/position, leg_left_joint/position, foot_left_joint/position]
  - states: [rootx/velocity, rootz/velocity, rooty/velocity, thigh_joint/velocity, leg_joint/velocity,
             foot_joint/velocity, thigh_left_joint/velocity, leg_left_joint/velocity, foot_left_joint/velocity]
    clip: [-10, 10]
reward:
  forward_velocity: {state: rootx/position, weight: 1.0}
  control_cost: 1.0e-3
  alive_bonus: 1.0
healthy:
  - {states: [rootz/position], range: [0.8, 2.0]}
  - {states: [rooty/position], range: [-1.0, 1.0]}
terminate_when_unhealthy: true
reset_noise: {scale: 5.0e-3, qpos: uniform, qvel: uniform}
