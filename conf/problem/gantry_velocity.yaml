# Seed 000's gantry as the original ran it: the joint is velocity-commanded
# (slider_to_cart/velocity, limit +-10) and the PID output is that command.
defaults:
  - gantry
  - _self_

model: pkg://evoframework.problems.gantry/gantry_velocity.xml
loops:
  - name: slider_to_cart
    command: slider_to_cart/velocity
    state: slider_to_cart/velocity
    reference:
      type: trapezoid
      accel: 4.0
      accel_time: 0.25
      hold_time: 3.0
      decel_time: 0.25
    gains:
      kp: [0.0, 50.0]
      ki: [0.0, 50.0]
      kd: [0.0, 1.0]
