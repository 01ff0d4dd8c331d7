# The original platform's gantry from its ROS 2 description: the .urdf.xacro with its <ros2_control> block
# (slider_to_cart: velocity command interface +-10, velocity state interface, an IMU), expanded by
# xacro; $(find gantry_description) resolves through `packages`. The PID law is control_toolbox's,
# so the written ros2_controllers.yaml means on the robot what it meant here.
defaults:
  - ros2_robot                # the neutral base: no other robot's keys
  - _self_

model: pkg://evoframework.problems.gantry/gantry_description/urdf/gantry.urdf.xacro
node_name: gantry_pid_controller
goal:
  state: slider_to_cart/position
  target: 3.25
  tolerance: 0.01
packages:
  gantry_description: pkg://evoframework.problems.gantry/gantry_description
xacro_args:
  command_interface: velocity
  command_limit: 10
floating_base: false          # the root link is `world`: fixed either way
servo_time_constant: 0.005    # the velocity interface's servo follows the command in half a tick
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
      # control_toolbox integrates after the command, so its kp is the classic kp + ki*dt:
      # the best reachable IAE (0.0062500, as gantry_velocity's) is at kp = 2.28, ki = 443, kd = 0.0057
      kp: [0.0, 3.0]
      ki: [0.0, 500.0]
      kd: [0.0, 0.05]
