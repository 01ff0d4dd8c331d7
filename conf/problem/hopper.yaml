# gymnasium's Hopper-v5, exactly (its model, observation, reward, termination, reset noise;
# tests/test_policy_gymnasium.py): a linear policy on running-normalised observations (ARS V2). See docs/policies.md.
defaults:
  - halfcheetah
  - _self_

model: pkg://evoframework.problems.mjcf_policy/assets/hopper.xml
node_name: hopper_policy
frame_skip: 4            # physics steps (timestep 0.002 s) per action: dt = 0.008 s
# qpos[1:] and qvel clipped to [-10, 10], as gymnasium's observation
observation:
  - states: [rootz/position, rooty/position, thigh_joint/position, leg_joint/position, foot_joint/position]
  - states: [rootx/velocity, rootz/velocity, rooty/velocity, thigh_joint/velocity, leg_joint/velocity,
             foot_joint/velocity]
    clip: [-10, 10]
reward:
  forward_velocity: {state: rootx/position, weight: 1.0}
  control_cost: 1.0e-3
  alive_bonus: 1.0
# gymnasium's is_healthy: z, the torso angle and every other state (qpos[2:], qvel) within open ranges
healthy:
  - {states: [rootz/position], range: [0.7, .inf]}
  - {states: [rooty/position], range: [-0.2, 0.2]}
  - states: [rooty/position, thigh_joint/position, leg_joint/position, foot_joint/position,
             rootx/velocity, rootz/velocity, rooty/velocity, thigh_joint/velocity, leg_joint/velocity,
             foot_joint/velocity]
    range: [-100, 100]
terminate_when_unhealthy: true
reset_noise: {scale: 5.0e-3, qpos: uniform, qvel: uniform}
