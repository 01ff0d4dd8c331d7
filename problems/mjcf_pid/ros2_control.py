"""The ``<ros2_control>`` blocks of a URDF: which interfaces the robot exposes, by name.

Each ``<joint name="J">`` gives ``J/<command>`` command interfaces (``effort``,
``velocity``, ``position``, with their ``<param name="min|max">`` limits) and
``J/<state>`` state interfaces; each ``<sensor name="S">`` gives ``S/<state>``
state interfaces (an IMU's ``orientation.x`` ... ``linear_acceleration.z``).
These are exactly the names ros2_control's controller manager uses, so a PID
loop config and the written ``ros2_controllers.yaml`` use them unchanged.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

from evoframework.errors import ConfigError

COMMAND_TYPES = ("effort", "velocity", "position")
#: IMU state interfaces (ros2_control's semantic_components::IMUSensor) -> MuJoCo sensor type
IMU_GROUPS = {"orientation": "framequat", "angular_velocity": "gyro", "linear_acceleration": "accelerometer"}
IMU_AXES = {
    "orientation": ("x", "y", "z", "w"),
    "angular_velocity": ("x", "y", "z"),
    "linear_acceleration": ("x", "y", "z"),
}
#: the axes in MuJoCo's sensordata order (framequat is w x y z)
MUJOCO_AXES = {
    "orientation": ("w", "x", "y", "z"),
    "angular_velocity": ("x", "y", "z"),
    "linear_acceleration": ("x", "y", "z"),
}
#: sensor_msgs/Imu's units
IMU_UNITS = {"orientation": "", "angular_velocity": "rad/s", "linear_acceleration": "m/s²"}


@dataclass(frozen=True)
class JointBlock:
    joint: str
    commands: dict[str, tuple[float, float]] = field(default_factory=dict)  # type -> (min, max)
    states: tuple[str, ...] = ()


@dataclass(frozen=True)
class SensorBlock:
    name: str
    frame: str | None
    states: tuple[str, ...] = ()


@dataclass(frozen=True)
class Ros2Control:
    """Every ``<ros2_control>`` block of a description, merged."""

    joints: dict[str, JointBlock]
    sensors: dict[str, SensorBlock]
    hardware: tuple[str, ...] = ()  # the blocks' names (e.g. GazeboSystem)

    def command_names(self) -> list[str]:
        return [f"{j.joint}/{c}" for j in self.joints.values() for c in j.commands]

    def state_names(self) -> list[str]:
        joints = [f"{j.joint}/{s}" for j in self.joints.values() for s in j.states]
        return joints + [f"{s.name}/{i}" for s in self.sensors.values() for i in s.states]

    def check(self, field_name: str, name: str, kind: str) -> None:
        """``name`` must be a ``kind`` ("command" or "state") interface the block declares."""
        names = self.command_names() if kind == "command" else self.state_names()
        if name not in names:
            raise ConfigError(
                field_name,
                f"must be a {kind} interface of the <ros2_control> block ({', '.join(names) or 'none'})",
                name,
            )


def _params(element: ET.Element) -> dict[str, str]:
    return {p.get("name", ""): (p.text or "").strip() for p in element.findall("param")}


def _limit(value: str | None, field_name: str, default: float) -> float:
    if value is None or value == "":
        return default
    try:
        return float(value)
    except ValueError:
        raise ConfigError(field_name, "must be a number", value) from None


def parse(robot: ET.Element) -> Ros2Control | None:
    """The merged ``<ros2_control>`` blocks of a ``<robot>``; None when there is none."""
    blocks = robot.findall("ros2_control")
    if not blocks:
        return None
    joints: dict[str, JointBlock] = {}
    sensors: dict[str, SensorBlock] = {}
    for block in blocks:
        for joint in block.findall("joint"):
            name = joint.get("name")
            where = f"ros2_control.joint[{name}]"
            if not name:
                raise ConfigError(
                    "model", "every <ros2_control> <joint> needs a name", ET.tostring(joint, encoding="unicode")[:80]
                )
            commands = {}
            for ci in joint.findall("command_interface"):
                kind = ci.get("name")
                if kind not in COMMAND_TYPES:
                    raise ConfigError(f"{where}.command_interface", f"must be one of {', '.join(COMMAND_TYPES)}", kind)
                p = _params(ci)
                low = _limit(p.get("min"), f"{where}.{kind}.min", -math.inf)
                high = _limit(p.get("max"), f"{where}.{kind}.max", math.inf)
                if not low < high:
                    raise ConfigError(f"{where}.{kind}", "min must be below max", [low, high])
                commands[kind] = (low, high)
            states = tuple(si.get("name", "") for si in joint.findall("state_interface"))
            joints[name] = JointBlock(name, commands, states)
        for sensor in block.findall("sensor"):
            name = sensor.get("name")
            if not name:
                raise ConfigError(
                    "model", "every <ros2_control> <sensor> needs a name", ET.tostring(sensor, encoding="unicode")[:80]
                )
            frame = _params(sensor).get("frame_id") or None
            states = tuple(si.get("name", "") for si in sensor.findall("state_interface"))
            sensors[name] = SensorBlock(name, frame, states)
    return Ros2Control(joints, sensors, tuple(b.get("name", "") for b in blocks))


def imu_groups(sensor: SensorBlock) -> list[str]:
    """The IMU groups (orientation, angular_velocity, linear_acceleration) a sensor exposes."""
    return [g for g in IMU_GROUPS if any(s.startswith(f"{g}.") for s in sensor.states)]
