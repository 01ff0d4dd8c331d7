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
      # the cart follows the command within a tick: kp < 1 for stability,
      # ki = 1/dt (100) is the deadbeat integrator
      kp: [0.0, 2.0]
      ki: [0.0, 200.0]
      kd: [0.0, 0.05]
