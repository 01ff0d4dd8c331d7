"""Hydra schemas of the Neato presets (``conf/problem/neato_*.yaml``): wrong types fail at composition."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Dict, List


@dataclass
class _NeatoSchema:
    _target_: str = ""
    controller: str = ""
    gene_bounds: List[float] = field(default_factory=lambda: [-20.0, 20.0])
    genes: Dict[str, Any] = field(default_factory=dict)
    episode_seconds: float = 30.0
    trials: int = 1
    start_radius: float = 5.0
    dt: float = 0.1
    max_forward: float = 0.3
    max_turn: float = 0.8 * math.pi
    noise: float = 0.1
    history: float = 0.1
    robot_radius: float = 0.165
    robot_mass: float = 3.5
    friction: float = 0.5
    substeps: int = 1
    arena_half_size: float = 10.0
    walls: bool = False
    stop_speed: float = 0.01
    stall_speed: float = 0.001
    stall_seconds: float = 2.0
    layout: str = "stacked"
    arenas_per_space: int = 32


@dataclass
class WaypointSchema(_NeatoSchema):
    _target_: str = "evoframework.problems.neato.WaypointProblem"
    controller: str = "linear4"
    trials: int = 4
    goal: List[float] = field(default_factory=lambda: [0.0, 0.0])
    goal_tolerance: float = 0.1


@dataclass
class LineupSchema(_NeatoSchema):
    _target_: str = "evoframework.problems.neato.LineupProblem"
    controller: str = "per_robot24"
    robots: int = 3
    episode_seconds: float = 20.0
    trials: int = 3
    max_start_r2: float = 0.5
    r2_goal: float = 0.99


@dataclass
class TagSchema(_NeatoSchema):
    _target_: str = "evoframework.problems.neato.TagProblem"
    controller: str = "linear4"
    episode_seconds: float = 20.0
    trials: int = 2
    start_radius: float = 3.0
    capture_radius: float = 0.5


def register(cs) -> None:
    cs.store(group="problem", name="neato_waypoint_schema", node=WaypointSchema)
    cs.store(group="problem", name="neato_lineup_schema", node=LineupSchema)
    cs.store(group="problem", name="neato_tag_schema", node=TagSchema)
