# The differential-drive robot steered by its IMU: a heading-rate loop reads the gyro's
# imu/angular_velocity.z (the <sensor name="imu"> of the <ros2_control> block) and commands the right
# wheel, while the left wheel's loop holds the forward speed. The same path as `diff_drive` (0.6 m
# straight, a left U-turn at 1.25 rad/s, 0.6 m back), asked for as a yaw rate instead of a right-wheel
# speed: the IMU, not the wheel encoder, closes the turn, so wheel slip no longer bends the path.
defaults:
  - diff_drive
  - _self_

node_name: diff_drive_heading_controller
loops:
  - name: left_wheel
    command: left_wheel_joint/velocity
    state: left_wheel_joint/velocity
    reference:
      type: piecewise    # rad/s: 6 = 0.3 m/s straight, 3 on the U-turn's inner side
      times:  [0.0, 0.5, 2.5, 3.0, 5.5, 6.0, 8.0, 8.5]
      values: [0.0, 6.0, 6.0, 3.0, 3.0, 6.0, 6.0, 0.0]
    gains: {kp: [0.0, 3.0], ki: [0.0, 500.0], kd: [0.0, 0.05]}
  - name: heading_rate
    command: right_wheel_joint/velocity   # the PID output is the right wheel's speed [rad/s]
    state: imu/angular_velocity.z         # the base's yaw rate from the IMU's gyro [rad/s]
    reference:
      type: piecewise    # rad/s: r (w_right - w_left) / track = 0.05 x 6 / 0.24 = 1.25 on the U-turn
      times:  [0.0, 0.5, 2.5, 3.0, 5.5, 6.0, 8.0, 8.5]
      values: [0.0, 0.0, 0.0, 1.25, 1.25, 0.0, 0.0, 0.0]
    # a yaw-rate error of 1 rad/s asks for r/track = 4.8 rad/s more of the right wheel: wider gain bounds
    gains: {kp: [0.0, 20.0], ki: [0.0, 2000.0], kd: [0.0, 0.2]}
