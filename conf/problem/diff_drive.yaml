# The original platform's differential-drive demo from its ROS 2 description alone: the URDF's <ros2_control>
# block gives left_wheel_joint/velocity and right_wheel_joint/velocity (command, +-10 rad/s) and
# position + velocity state interfaces. One PID loop per wheel, trained together, tracks wheel-speed
# profiles that drive the robot 0.6 m straight, a U-turn to the left, and 0.6 m back.
defaults:
  - /mjcf_pid_schema@_here_
  - _self_

_target_: evoframework.problems.mjcf_pid.MjcfPidProblem
model: pkg://evoframework.problems.diff_drive/diff_drive_description/urdf/diff_drive.urdf
node_name: diff_drive_pid_controller
control_rate_hz: 100
timestep: 0.001
time_limit: 8.5
fitness: iae             # summed over both wheels [rad]
divergence: 100.0        # |wheel speed| [rad/s] that counts as a critical failure
settle_velocity: 0.001
threads: 0
goal: null
packages: null           # a plain .urdf with no package:// meshes
xacro_args: null
floating_base: null      # detected: the root link (base_footprint) is not `world`
servo_time_constant: 0.005
servo_gains:
  # a wheel's own inertia (dof_M0 = 2.5e-4) misses the 2.45 kg it carries: kv from the rolling
  # robot's inertia seen at the wheel, I_w + (M/2) r^2 = 3.3e-3 kg m^2, over 5 ms
  left_wheel_joint/velocity: 0.65
  right_wheel_joint/velocity: 0.65
randomize: null          # domain randomisation over `trials` plants: see gantry.yaml
trials: 1
validation_trials: 30      # randomised training: the winner is validated on these plants (see gantry.yaml)
validation_seed: 20261215
validation_top: 3
law:
  type: control_toolbox
  antiwindup_strategy: conditional_integration
  i_clamp_min: -.inf
  i_clamp_max: .inf
  tracking_time_constant: 0.0
  error_deadband: 2.220446049250313e-16
loops:
  - name: left_wheel
    command: left_wheel_joint/velocity
    state: left_wheel_joint/velocity
    reference:
      type: piecewise    # rad/s: 6 = 0.3 m/s straight, 3 vs 9 on the U-turn (1.25 rad/s)
      times:  [0.0, 0.5, 2.5, 3.0, 5.5, 6.0, 8.0, 8.5]
      values: [0.0, 6.0, 6.0, 3.0, 3.0, 6.0, 6.0, 0.0]
    gains: {kp: [0.0, 3.0], ki: [0.0, 500.0], kd: [0.0, 0.05]}
  - name: right_wheel
    command: right_wheel_joint/velocity
    state: right_wheel_joint/velocity
    reference:
      type: piecewise
      times:  [0.0, 0.5, 2.5, 3.0, 5.5, 6.0, 8.0, 8.5]
      values: [0.0, 6.0, 6.0, 9.0, 9.0, 6.0, 6.0, 0.0]
    gains: {kp: [0.0, 3.0], ki: [0.0, 500.0], kd: [0.0, 0.05]}
