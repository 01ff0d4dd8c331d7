# gymnasium's Swimmer-v5, exactly (its model, observation, reward, reset noise; tests/test_policy_gymnasium.py):
# a linear policy on running-normalised observations (ARS V2). See docs/policies.md.
defaults:
  - halfcheetah
  - _self_

model: pkg://evoframework.problems.mjcf_policy/assets/swimmer.xml
node_name: swimmer_policy
frame_skip: 4            # physics steps (timestep 0.01 s) per action: dt = 0.04 s
# qpos[2:] and qvel, as gymnasium's observation
observation:
  - states: [free_body_rot/position, motor1_rot/position, motor2_rot/position]
  - states: [slider1/velocity, slider2/velocity, free_body_rot/velocity, motor1_rot/velocity, motor2_rot/velocity]
reward:
  forward_velocity: {state: slider1/position, weight: 1.0}
  control_cost: 1.0e-4
  alive_bonus: 0.0
healthy: []
terminate_when_unhealthy: false
reset_noise: {scale: 0.1, qpos: uniform, qvel: uniform}
