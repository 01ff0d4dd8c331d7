# The neutral base of a robot described for ROS 2 (.urdf / .xacro with a <ros2_control> block): every key a
# PID problem needs, no robot. Inherit it for your own robot and name yours (docs/ros2.md, "Your own robot"):
#   defaults: [ros2_robot, _self_]
#   model: path/to/robot.urdf.xacro
#   packages: {my_robot_description: path/to/my_robot_description}
#   floating_base: false        # only when the root link is not `world`: false = fixed (an arm), true = mobile
#   loops: [{command: joint1/velocity, state: joint1/velocity, reference: {...}, gains: {...}}]
# It inherits the generic settings (fitness, divergence, validation, ...) from `gantry` and resets every key
# that names the gantry, so nothing of another robot (its packages, xacro_args, servo_gains, goal) reaches yours.
defaults:
  - gantry
  - _self_

model: ""                     # your robot's .urdf / .urdf.xacro (a path, or pkg://python.package/file)
node_name: pid_controller     # the controller's name in ros2_controllers.yaml
timestep: 0.001               # a URDF carries no physics step
goal: null                    # {state: <joint>/position, target, tolerance} to stop early at a goal
packages: null                # {package: folder} for $(find pkg) and package:// URIs
xacro_args: null              # {name: value} for the description's <xacro:arg>s
floating_base: null           # a root link other than `world` must say: false (fixed) or true (mobile)
servo_time_constant: null     # null: half the control period (velocity/position interfaces follow within it)
servo_gains: null             # null: derived from each joint's inertia; {<joint>/<interface>: gain} overrides
law:
  type: control_toolbox       # ROS 2 control_toolbox's Pid (Jazzy), as pid_controller computes it
  antiwindup_strategy: conditional_integration
  i_clamp_min: -.inf
  i_clamp_max: .inf
  tracking_time_constant: 0.0
  error_deadband: 2.220446049250313e-16
loops: []                     # one {name, command, state, reference, gains} per PID loop
