"""The differential-drive world: many arenas of Neato robots stepped together in pymunk.

An *arena* is one independent episode: a handful of robots that see and bump
into each other (and the arena walls, when there are any) but nothing else.
The problems put one arena per (individual, trial); a co-evolution task puts
robots of two populations (two teams) into the same arena. The world itself
only knows arenas and robots: who controls a robot is the caller's business.

Every tick (seed 001's model, all parameters in :class:`Dynamics`):

1. commands are clipped: forward to ``[0, max_forward]``, turn to ``±max_turn``;
2. packet drop: where ``drop`` is true the new command is ignored and the
   previous (smoothed) velocity is kept; elsewhere each command is scaled by
   its noise factor (drawn from ``U[1 - noise, 1 + noise]`` by the caller) and
   smoothed: ``v = history * v + (1 - history) * command``;
3. the heading turns first (``heading + turn * dt``), then the robot drives
   ``forward * dt`` along the new heading (seed 001 updated the heading before
   the position) -- pymunk integrates exactly this when the body velocity is
   set along the new heading and the angular velocity to the turn rate;
4. contacts (robots of one arena, walls) are resolved by pymunk. Chipmunk moves
   the bodies *before* it solves contacts, so within one physics step robots
   driving into each other overlap by up to that step's approach (<= 6 cm
   head-on at full speed and 10 Hz); ``substeps=2`` brings that down to the
   1 mm slop at twice the physics cost.

Isolation of arenas: every arena gets one bit of the 32-bit ``ShapeFilter``
category/mask, so its robots and walls collide only with each other. A space
holds at most 32 arenas that way; more arenas either go to several spaces
(``layout="stacked"``: all arenas share the same coordinates, which keeps
floating point results independent of how many arenas run together) or to
far-apart places in one space (``layout="spread"``; bits repeat every 32
arenas, distance keeps them apart). ``benchmarks/bench_neato.py`` measures both.

All body state goes in and out through ``pymunk.batch`` (one call per space
and direction per tick); the control law is numpy over all robots at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk
import pymunk.batch as pb

from evoframework.errors import ConfigError, require_choice, require_float, require_int

LAYOUTS = ("stacked", "spread")
MAX_BITS = 32
COLLISION_SLOP = 0.001  #: [m] overlap pymunk tolerates (its default, 0.1, is meant for pixels)

_SET_FIELDS = pb.BodyFields.ANGLE | pb.BodyFields.VELOCITY | pb.BodyFields.ANGULAR_VELOCITY
_GET_FIELDS = pb.BodyFields.ANGLE | pb.BodyFields.POSITION
_RESET_FIELDS = pb.BodyFields.ANGLE | pb.BodyFields.POSITION | pb.BodyFields.VELOCITY | pb.BodyFields.ANGULAR_VELOCITY


def wrap_angle(a):
    """Angle(s) wrapped to [-pi, pi)."""
    return (np.asarray(a, dtype=float) + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class Dynamics:
    """Robot model (seed 001's defaults)."""

    dt: float = 0.1  #: control tick [s] (10 Hz)
    max_forward: float = 0.3  #: forward speed cap [m/s]; no reverse
    max_turn: float = 0.8 * math.pi  #: turn-rate cap [rad/s]
    noise: float = 0.1  #: packet-drop probability and multiplicative noise half-width
    history: float = 0.1  #: velocity smoothing weight of the previous velocity
    radius: float = 0.165  #: robot radius [m] (Neato: ~0.33 m diameter)
    mass: float = 3.5  #: [kg]
    friction: float = 0.5  #: robot-robot and robot-wall friction
    substeps: int = 1  #: physics steps per control tick

    def __post_init__(self) -> None:
        require_float("dt", self.dt, 0.0, strict_minimum=True)
        require_float("max_forward", self.max_forward, 0.0)
        require_float("max_turn", self.max_turn, 0.0)
        require_float("noise", self.noise, 0.0, 1.0)
        require_float("history", self.history, 0.0, 1.0)
        if self.history >= 1.0:
            raise ConfigError("history", "must be a finite number >= 0.0 and < 1.0", self.history)
        require_float("robot_radius", self.radius, 0.0, strict_minimum=True)
        require_float("robot_mass", self.mass, 0.0, strict_minimum=True)
        require_float("friction", self.friction, 0.0)
        require_int("substeps", self.substeps, 1)


@dataclass(frozen=True)
class Arena:
    """The square every episode runs in: ``[-half_size, half_size]^2`` around the origin."""

    half_size: float = 10.0  #: leaving this square (no walls) is a critical failure
    walls: bool = False  #: static walls on the square's edges
    wall_thickness: float = 0.05

    def __post_init__(self) -> None:
        require_float("arena.half_size", self.half_size, 0.0, strict_minimum=True)
        if not isinstance(self.walls, bool):
            raise ConfigError("arena.walls", "must be true or false", self.walls)
        require_float("arena.wall_thickness", self.wall_thickness, 0.0, strict_minimum=True)


class NeatoWorld:
    """``n_arenas`` arenas of ``robots`` robots each, stepped together.

    Arrays are shaped ``(n_arenas, robots)`` (positions ``(n_arenas, robots, 2)``,
    in each arena's own coordinates).
    """

    def __init__(
        self,
        n_arenas: int,
        robots: int,
        dynamics: Dynamics | None = None,
        arena: Arena | None = None,
        layout: str = "stacked",
        arenas_per_space: int = MAX_BITS,
    ):
        self.n_arenas = require_int("arenas", n_arenas, 1)
        self.robots = require_int("robots", robots, 1)
        self.dynamics = dynamics or Dynamics()
        self.arena = arena or Arena()
        self.layout = require_choice("layout", layout, LAYOUTS)
        self.arenas_per_space = require_int("arenas_per_space", arenas_per_space, 1, MAX_BITS)
        dyn = self.dynamics
        n, r = self.n_arenas, self.robots
        self.offsets = np.zeros((n, 2))
        if self.layout == "stacked":
            space_of = np.arange(n) // self.arenas_per_space
            bit_of = np.arange(n) % self.arenas_per_space
        else:  # one space, arenas on a grid far apart
            space_of = np.zeros(n, dtype=int)
            bit_of = np.arange(n) % MAX_BITS
            side = int(math.ceil(math.sqrt(n)))
            pitch = 4.0 * self.arena.half_size + 10.0
            idx = np.arange(n)
            self.offsets = np.stack([(idx % side) * pitch, (idx // side) * pitch], axis=1).astype(float)
        self.spaces: list[pymunk.Space] = []
        self._slices: list[slice] = []  # robots (flat, arena-major) of each space
        self._rows: list[np.ndarray] = []  # records (native body order) that are robots ...
        self._index: list[np.ndarray] = []  # ... and their flat (arena-major) robot index
        self._records: list[int] = []  # records per space (robots + the static body holding walls)
        moment = pymunk.moment_for_circle(dyn.mass, 0.0, dyn.radius)
        for s in range(int(space_of.max()) + 1):
            arenas = np.flatnonzero(space_of == s)
            space = pymunk.Space()
            space.gravity = (0.0, 0.0)
            space.damping = 1.0
            space.iterations = 10
            space.collision_slop = COLLISION_SLOP
            space.collision_bias = 0.0  # push overlaps fully apart in the next step
            ids = []
            for a in arenas:
                filt = pymunk.ShapeFilter(categories=1 << int(bit_of[a]), mask=1 << int(bit_of[a]))
                for _ in range(r):
                    body = pymunk.Body(dyn.mass, moment)
                    shape = pymunk.Circle(body, dyn.radius)
                    shape.friction = dyn.friction
                    shape.elasticity = 0.0
                    shape.filter = filt
                    space.add(body, shape)
                    ids.append(body.id)
                if self.arena.walls:
                    self._add_walls(space, self.offsets[a], filt)
            self.spaces.append(space)
            self._slices.append(slice(int(arenas[0]) * r, (int(arenas[-1]) + 1) * r))
            buf = pb.Buffer()
            pb.get_space_bodies(space, pb.BodyFields.BODY_ID, buf)
            native = np.frombuffer(buf.int_buf(), dtype=np.uintp).copy()
            where = {bid: i for i, bid in enumerate(ids)}
            rows = np.array([i for i, b in enumerate(native) if int(b) in where], dtype=int)
            self._rows.append(rows)
            self._index.append(self._slices[-1].start + np.array([where[int(native[i])] for i in rows], dtype=int))
            self._records.append(len(native))
        self._get_layout = pb.get_body_layout(_GET_FIELDS)
        self._set_layout = pb.get_body_layout(_SET_FIELDS)
        self._reset_layout = pb.get_body_layout(_RESET_FIELDS)
        self._get_buf = [pb.Buffer() for _ in self.spaces]
        # static bodies keep zero angle and velocity rows in the set records
        self._set_rec = [np.zeros((m, self._set_layout.float_stride)) for m in self._records]
        self._set_buf = []
        for rec in self._set_rec:
            b = pb.Buffer()
            b.set_float_buf(rec.reshape(-1))
            self._set_buf.append(b)
        # smoothed velocity state of every robot
        self.forward = np.zeros((n, r))
        self.turn = np.zeros((n, r))
        self.position = np.zeros((n, r, 2))
        self.heading = np.zeros((n, r))
        self.ticks = 0

    def _add_walls(self, space: pymunk.Space, centre: np.ndarray, filt: pymunk.ShapeFilter) -> None:
        h = self.arena.half_size + self.arena.wall_thickness
        cx, cy = float(centre[0]), float(centre[1])
        corners = [(cx - h, cy - h), (cx + h, cy - h), (cx + h, cy + h), (cx - h, cy + h)]
        for i in range(4):
            seg = pymunk.Segment(space.static_body, corners[i], corners[(i + 1) % 4], self.arena.wall_thickness)
            seg.friction = self.dynamics.friction
            seg.elasticity = 0.0
            seg.filter = filt
            space.add(seg)

    # -- state in and out ---------------------------------------------------------------
    def reset(self, position: np.ndarray, heading: np.ndarray) -> None:
        """Place every robot (arena coordinates) at rest; arrays broadcast to (n_arenas, robots[, 2])."""
        n, r = self.n_arenas, self.robots
        position = np.broadcast_to(np.asarray(position, dtype=float), (n, r, 2))
        heading = wrap_angle(np.broadcast_to(np.asarray(heading, dtype=float), (n, r)))
        world = (position + self.offsets[:, None, :]).reshape(-1, 2)
        lay = self._reset_layout
        for space, rows, idx, m in zip(self.spaces, self._rows, self._index, self._records):
            rec = np.zeros((m, lay.float_stride))
            rec[rows, lay[pb.BodyFields.ANGLE][0]] = heading.reshape(-1)[idx]
            p = lay[pb.BodyFields.POSITION][0]
            rec[rows, p : p + 2] = world[idx]
            buf = pb.Buffer()
            buf.set_float_buf(rec.reshape(-1))
            pb.set_space_bodies(space, _RESET_FIELDS, buf)
        self.forward[:] = 0.0
        self.turn[:] = 0.0
        self.ticks = 0
        self._read()

    def _read(self) -> None:
        lay = self._get_layout
        a0 = lay[pb.BodyFields.ANGLE][0]
        p0 = lay[pb.BodyFields.POSITION][0]
        angle = np.empty(self.n_arenas * self.robots)
        pos = np.empty((self.n_arenas * self.robots, 2))
        for space, rows, idx, buf in zip(self.spaces, self._rows, self._index, self._get_buf):
            buf.clear()
            pb.get_space_bodies(space, _GET_FIELDS, buf)
            rec = np.frombuffer(buf.float_buf(), dtype=float).reshape(-1, lay.float_stride)[rows]
            angle[idx] = rec[:, a0]
            pos[idx] = rec[:, p0 : p0 + 2]
        self.heading = wrap_angle(angle).reshape(self.n_arenas, self.robots)
        self.position = pos.reshape(self.n_arenas, self.robots, 2) - self.offsets[:, None, :]

    # -- one control tick ---------------------------------------------------------------
    def step(
        self,
        forward_cmd: np.ndarray,
        turn_cmd: np.ndarray,
        drop: np.ndarray | bool = False,
        forward_factor: np.ndarray | float = 1.0,
        turn_factor: np.ndarray | float = 1.0,
        frozen: np.ndarray | None = None,
    ) -> None:
        """Apply one tick of commands (arrays broadcast to (n_arenas, robots)).

        ``frozen`` (n_arenas,) stops the robots of finished arenas where they are.
        """
        dyn = self.dynamics
        h = dyn.history
        fwd = np.clip(forward_cmd, 0.0, dyn.max_forward) * forward_factor
        trn = np.clip(turn_cmd, -dyn.max_turn, dyn.max_turn) * turn_factor
        keep = np.broadcast_to(drop, self.forward.shape)
        self.forward = np.where(keep, self.forward, h * self.forward + (1.0 - h) * fwd)
        self.turn = np.where(keep, self.turn, h * self.turn + (1.0 - h) * trn)
        if frozen is not None:
            stop = np.asarray(frozen, dtype=bool)[:, None]
            self.forward = np.where(stop, 0.0, self.forward)
            self.turn = np.where(stop, 0.0, self.turn)
        new_heading = self.heading + self.turn * dyn.dt
        vx = (self.forward * np.cos(new_heading)).reshape(-1)
        vy = (self.forward * np.sin(new_heading)).reshape(-1)
        heading = self.heading.reshape(-1)
        turn = self.turn.reshape(-1)
        lay = self._set_layout
        a0 = lay[pb.BodyFields.ANGLE][0]
        v0 = lay[pb.BodyFields.VELOCITY][0]
        w0 = lay[pb.BodyFields.ANGULAR_VELOCITY][0]
        sub_dt = dyn.dt / dyn.substeps
        for space, rows, idx, rec, buf in zip(self.spaces, self._rows, self._index, self._set_rec, self._set_buf):
            rec[rows, a0] = heading[idx]
            rec[rows, v0] = vx[idx]
            rec[rows, v0 + 1] = vy[idx]
            rec[rows, w0] = turn[idx]
            pb.set_space_bodies(space, _SET_FIELDS, buf)
            for _ in range(dyn.substeps):
                space.step(sub_dt)
        self.ticks += 1
        self._read()

    @property
    def speed(self) -> np.ndarray:
        """Smoothed forward speed of every robot (n_arenas, robots)."""
        return self.forward

    @property
    def bodies(self) -> int:
        return self.n_arenas * self.robots
