# The original platform's differential-drive demo from its ROS 2 description alone: the URDF's <ros2_control>
# block gives left_wheel_joint/velocity and right_wheel_joint/velocity (command, +-10 rad/s) and
# position + velocity state interfaces. One PID loop per wheel, trained together, tracks wheel-speed
# profiles that drive the robot 0.6 m straight, a U-turn to the left, and 0.6 m back.
defaults:
  - ros2_robot           # the neutral base: no other robot's keys
  - _self_

model: pkg://evoframework.problems.diff_drive/diff_drive_description/urdf/diff_drive.urdf
node_name: diff_drive_pid_controller
time_limit: 8.5
fitness: iae             # summed over both wheels [rad]
divergence: 100.0        # |wheel speed| [rad/s] that counts as a critical failure
floating_base: true      # a mobile robot: the root link (base_footprint) gets a free joint and a floor
servo_time_constant: 0.005
# the wheels' velocity servos: kv from the inertia each wheel moves, the robot it rolls included (no servo_gains)
loops:
  - name: left_wheel
    command: left_wheel_joint/velocity
    state: left_wheel_joint/velocity
    reference:
      type: piecewise    # rad/s: 6 = 0.3 m/s straight, 3 vs 9 on the U-turn (1.25 rad/s)
      times:  [0.0, 0.5, 2.5, 3.0, 5.5, 6.0, 8.0, 8.5]
      values: [0.0, 6.0, 6.0, 3.0, 3.0, 6.0, 6.0, 0.0]
    gains: {kp: [0.0, 1.5], ki: [0.0, 200.0], kd: [0.0, 0.01]}
  - name: right_wheel
    command: right_wheel_joint/velocity
    state: right_wheel_joint/velocity
    reference:
      type: piecewise
      times:  [0.0, 0.5, 2.5, 3.0, 5.5, 6.0, 8.0, 8.5]
      values: [0.0, 6.0, 6.0, 9.0, 9.0, 6.0, 6.0, 0.0]
    gains: {kp: [0.0, 1.5], ki: [0.0, 200.0], kd: [0.0, 0.01]}
