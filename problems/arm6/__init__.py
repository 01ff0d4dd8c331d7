"""A 6-joint arm described for ROS 2 (URDF + ``<ros2_control>``), its joints tuned together.

Only the description ships here; the problem is
:class:`evoframework.problems.mjcf_pid.MjcfPidProblem` on that URDF, and
``conf/problem/arm6.yaml`` is the config: one PID loop per joint (``joint_<i>/effort``
commanding, ``joint_<i>/position`` read), all six trained together, gravity and the
links' coupling included.
"""

MODEL = "pkg://evoframework.problems.arm6/arm6_description/urdf/arm6.urdf"
JOINTS = tuple(f"joint_{i}" for i in range(1, 7))
