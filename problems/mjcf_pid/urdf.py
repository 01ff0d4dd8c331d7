"""A URDF (or xacro) robot with a ``<ros2_control>`` block, as a MuJoCo model with actuators.

MuJoCo's URDF import (``mujoco.MjSpec.from_string``) builds bodies, joints,
inertias and collision geoms but no actuators and no sensors; this module adds
them from the ``<ros2_control>`` block, named by ros2_control's interface names
(``slider_to_cart/velocity``), so :mod:`.interfaces` finds them by name:

* ``effort``   -> a motor (``gear 1``), ``ctrlrange`` = the interface's min/max.
* ``velocity`` -> a velocity servo, force ``kv (u - qdot)``, ``kv = M / tau``:
  ``M`` is the joint's own inertia at the initial pose (``dof_M0``) and ``tau``
  (``servo_time_constant``, default half the control period) the servo's time
  constant -- a hardware velocity interface is a drive's inner loop that follows
  the command within a control tick. The gantry: 1 kg, tau 5 ms -> kv 200, the
  hand-written MJCF's value. ``servo_gains`` sets kv per interface when ``M``
  misses the load (a wheel carrying a robot).
* ``position`` -> a critically damped position servo: ``kp = M / tau^2``,
  ``kv = 2 M / tau``.

Servo forces are bounded by the URDF's ``<limit effort>`` (MuJoCo's import
makes it the joint's ``actuatorfrcrange``); the ``implicitfast`` integrator
keeps stiff servos stable at the physics step.

URDF details:

* The ``world`` link is MuJoCo's world body; fixed joints fuse their child into
  the parent (``fusestatic``, MuJoCo's URDF default): a fixed 100 kg slide bar
  becomes part of the world, an IMU link part of the body it is fixed to.
* A root link other than ``world`` is a mobile robot: with ``floating_base``
  (``None``: detected that way) it gets a free joint and a floor plane at
  ``z = 0`` to stand on (REP 105: ``base_footprint`` on the ground).
* Visual geometry is dropped (``discardvisual``); collision geometry collides.
* A moving link without ``<inertial>`` takes its inertia from its collision
  geometry at 1000 kg/m^3 (MuJoCo's ``inertiafromgeom``); with neither it is an
  error naming the link.
* ``<limit lower upper>`` -> joint range, ``effort`` -> force range; the
  ``velocity`` limit has no MuJoCo equivalent (the command interface's min/max
  clamp the command instead). ``<dynamics damping friction>`` -> ``damping``,
  ``frictionloss``.
* ``<gazebo reference="link">``: ``<mu1>`` becomes the sliding friction of the
  link's geoms; an ``<sensor type="imu">`` there names the IMU's link; every
  other Gazebo extension is ignored (it configures Gazebo, not the robot).
* IMU state interfaces -> MuJoCo ``framequat`` (orientation, MuJoCo order
  w x y z), ``gyro`` and ``accelerometer`` sensors on a site at the IMU link,
  named ``<sensor>/orientation`` etc.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from evoframework.errors import ConfigError, require_bool, require_float

from . import ros2_control as rc
from .description import PackageResolver, expand
from .interfaces import SensorColumn

#: the joint types that move (anything else is fused when fixed)
MOVING = ("revolute", "continuous", "prismatic", "floating", "planar")


@dataclass(frozen=True)
class RobotDescription:
    """What the problem (and ros2_controllers.yaml) needs to know about a URDF robot."""

    path: str
    robot_name: str
    ros2_control: rc.Ros2Control | None
    floating_base: bool
    root_link: str
    #: MuJoCo sensor name -> (first sensordata column, width) for IMU state interfaces
    sensor_columns: dict[str, tuple[int, int]]
    #: every sensor state interface of the block (``imu/angular_velocity.z``) -> its sensordata column,
    #: None for one MuJoCo has no equivalent of
    sensor_states: dict[str, SensorColumn | None] = field(default_factory=dict)
    #: the plain URDF it was built from (xacro expanded, mesh paths absolute): what a run folder stores
    expanded: str = ""
    #: ``packages`` as resolved when it was loaded (absolute folders)
    packages: dict[str, str] = field(default_factory=dict)

    def readable_sensor_states(self) -> dict[str, SensorColumn]:
        return {name: column for name, column in self.sensor_states.items() if column is not None}


def _one_line(exc: Exception) -> str:
    text = str(exc).strip()
    return " ".join(text.splitlines()[:2]) if text else type(exc).__name__


def load_urdf(
    path: str,
    packages: Mapping[str, str] | None = None,
    xacro_args: Mapping[str, Any] | None = None,
    floating_base: bool | None = None,
    control_period: float = 0.01,
    servo_time_constant: float | None = None,
    servo_gains: Mapping[str, float] | None = None,
) -> tuple[mujoco.MjModel, RobotDescription]:
    resolver = PackageResolver(packages, base_dir=os.path.dirname(path))
    expanded = expand(path, resolver, xacro_args)
    robot = ET.fromstring(expanded)
    if robot.tag != "robot":
        raise ConfigError("model", "a URDF's root element must be <robot>", robot.tag)
    block = rc.parse(robot)
    root_link = _root_link(robot)
    floating = (root_link != "world") if floating_base is None else require_bool("floating_base", floating_base)
    if floating and root_link == "world":
        raise ConfigError("floating_base", "needs a root link other than 'world' (the world cannot float)", True)
    imu_links = _gazebo(robot)
    frictions = _gazebo_friction(robot)
    _check_inertias(robot, root_link, floating)
    for tag in ("ros2_control", "gazebo", "transmission"):
        for element in robot.findall(tag):
            robot.remove(element)
    try:
        spec = mujoco.MjSpec.from_string(ET.tostring(robot, encoding="unicode"))
    except ValueError as exc:
        raise ConfigError("model", f"MuJoCo cannot read this URDF ({_one_line(exc)})", path) from None
    spec.strippath = False  # mesh paths were made absolute; keep them
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    for link, mu in frictions.items():
        body = spec.body(link)
        for geom in body.geoms if body is not None else []:
            geom.friction[0] = mu
    if floating:
        body = spec.body(root_link)
        if body is None:
            raise ConfigError("model", "the root link has no body after import", root_link)
        body.add_freejoint(name=f"{root_link}_floating")
        spec.worldbody.add_geom(
            name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05], rgba=[0.9, 0.9, 0.9, 1]
        )
    sensor_names = _add_imus(spec, block, imu_links) if block else []
    base = _compile(spec, path)
    if block:
        tau = 0.5 * control_period if servo_time_constant is None else float(servo_time_constant)
        if not tau > 0:
            raise ConfigError("servo_time_constant", "must be > 0 seconds", servo_time_constant)
        _add_actuators(spec, base, block, tau, _servo_gains(servo_gains))
    model = _compile(spec, path)
    columns = {
        name: (int(model.sensor_adr[i]), int(model.sensor_dim[i]))
        for name in sensor_names
        for i in [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)]
    }
    states = _sensor_states(block, columns) if block else {}
    return model, RobotDescription(
        path, robot.get("name", ""), block, floating, root_link, columns, states, expanded, dict(resolver.packages)
    )


def _sensor_states(block: rc.Ros2Control, columns: dict[str, tuple[int, int]]) -> dict[str, SensorColumn | None]:
    """``<sensor>/<group>.<axis>`` -> its sensordata column (MuJoCo's quaternion is w x y z, ROS's x y z w)."""
    out: dict[str, SensorColumn | None] = {}
    for sensor in block.sensors.values():
        for interface in sensor.states:
            group, _, axis = interface.partition(".")
            name = f"{sensor.name}/{interface}"
            mujoco_sensor = columns.get(f"{sensor.name}/{group}")
            axes = rc.MUJOCO_AXES.get(group, ())
            if mujoco_sensor is None or axis not in axes:
                out[name] = None
            else:
                out[name] = SensorColumn(mujoco_sensor[0] + axes.index(axis), rc.IMU_UNITS[group])
    return out


def _compile(spec: mujoco.MjSpec, path: str) -> mujoco.MjModel:
    try:
        return spec.compile()
    except ValueError as exc:
        raise ConfigError("model", f"MuJoCo cannot compile this URDF ({_one_line(exc)})", path) from None


def _root_link(robot: ET.Element) -> str:
    links = [link.get("name", "") for link in robot.findall("link")]
    children = {j.find("child").get("link") for j in robot.findall("joint") if j.find("child") is not None}
    roots = [name for name in links if name not in children]
    if len(roots) != 1:
        raise ConfigError("model", "a URDF needs exactly one root link (a link that is no joint's child)", roots)
    return roots[0]


def _check_inertias(robot: ET.Element, root_link: str, floating: bool) -> None:
    """A moving body with no mass to simulate: say which link.

    Links joined by fixed joints become one MuJoCo body, so a massless
    ``base_footprint`` is fine when a ``base_link`` with an inertia is fixed to it.
    """
    joints = [j for j in robot.findall("joint") if j.find("parent") is not None and j.find("child") is not None]
    fixed_children: dict[str, list[str]] = {}
    moving = {root_link} if floating else set()
    for j in joints:
        parent, child = j.find("parent").get("link"), j.find("child").get("link")
        if j.get("type") in MOVING:
            moving.add(child)
        else:
            fixed_children.setdefault(parent, []).append(child)
    has_mass = {
        link.get("name")
        for link in robot.findall("link")
        if link.find("inertial") is not None or link.find("collision") is not None
    }

    def fused(name: str) -> list[str]:
        out = [name]
        for child in fixed_children.get(name, []):
            out += fused(child)
        return out

    for name in sorted(moving):
        if not any(member in has_mass for member in fused(name)):
            raise ConfigError(
                "model", f"link {name!r} moves but has no <inertial> and no <collision> to derive one from", name
            )


def _gazebo(robot: ET.Element) -> dict[str, str]:
    """Gazebo IMU sensors: sensor name -> the link they are attached to."""
    imus = {}
    for gz in robot.findall("gazebo"):
        link = gz.get("reference")
        for sensor in gz.findall("sensor"):
            if link and sensor.get("type") == "imu":
                imus[sensor.get("name", link)] = link
    return imus


def _gazebo_friction(robot: ET.Element) -> dict[str, float]:
    """``<gazebo reference="link"><mu1>``: link -> sliding friction of its geoms."""
    out = {}
    for gz in robot.findall("gazebo"):
        link, mu1 = gz.get("reference"), gz.find("mu1")
        if not link or mu1 is None or not (mu1.text or "").strip():
            continue
        try:
            out[link] = float(mu1.text)
        except ValueError:
            raise ConfigError(f"gazebo[{link}].mu1", "must be a number", mu1.text) from None
    return out


def _add_imus(spec: mujoco.MjSpec, block: rc.Ros2Control, gazebo_imus: dict[str, str]) -> list[str]:
    names = []
    for sensor in block.sensors.values():
        groups = rc.imu_groups(sensor)
        if not groups:
            continue  # not an IMU: no MuJoCo equivalent is assumed
        link = sensor.frame or gazebo_imus.get(sensor.name) or sensor.name
        body = spec.body(link)
        if body is None:
            raise ConfigError(f"ros2_control.sensor[{sensor.name}]", "its frame_id must name a link", link)
        site = body.add_site(name=f"{sensor.name}_site")
        for group in groups:
            name = f"{sensor.name}/{group}"
            kind = getattr(mujoco.mjtSensor, f"mjSENS_{rc.IMU_GROUPS[group].upper()}")
            spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site.name)
            names.append(name)
    return names


def _servo_gains(gains: Any) -> dict[str, float]:
    """``servo_gains``: {command interface: gain > 0} (null: none)."""
    if gains is None:
        return {}
    if not isinstance(gains, Mapping):
        raise ConfigError("servo_gains", "must map command interfaces to gains > 0, or be null", gains)
    return {
        str(name): require_float(f"servo_gains.{name}", value, 0.0, strict_minimum=True)
        for name, value in gains.items()
    }


def _add_actuators(
    spec: mujoco.MjSpec, base: mujoco.MjModel, block: rc.Ros2Control, tau: float, gains: dict[str, float]
) -> None:
    unknown = sorted(set(gains) - set(block.command_names()))
    if unknown:
        raise ConfigError(
            "servo_gains", f"keys must be command interfaces ({', '.join(block.command_names())})", unknown
        )
    for joint in block.joints.values():
        jid = mujoco.mj_name2id(base, mujoco.mjtObj.mjOBJ_JOINT, joint.joint)
        if jid < 0 and joint.commands:
            raise ConfigError(f"ros2_control.joint[{joint.joint}]", "names no moving joint of the URDF", joint.joint)
        inertia = float(base.dof_M0[base.jnt_dofadr[jid]]) if jid >= 0 else 0.0
        for kind, (low, high) in joint.commands.items():
            name = f"{joint.joint}/{kind}"
            act = spec.add_actuator(name=name, target=joint.joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
            if kind == "effort":
                act.set_to_motor()
            elif kind == "velocity":
                act.set_to_velocity(kv=float(gains.get(name, inertia / tau)))
            else:
                kp = float(gains.get(name, inertia / tau**2))
                act.set_to_position(kp=kp, kv=2.0 * np.sqrt(kp * inertia))
            if np.isfinite(low) or np.isfinite(high):
                act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
                act.ctrlrange = [low if np.isfinite(low) else -1e10, high if np.isfinite(high) else 1e10]
