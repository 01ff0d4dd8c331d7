"""Hydra schemas of the Neato presets (``conf/problem/neato_*.yaml``): types only, the values live in the YAML."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, List, Optional

from omegaconf import MISSING


@dataclass
class _NeatoSchema:
    _target_: str = MISSING
    controller: str = MISSING
    robots: int = MISSING
    gene_bounds: List[float] = MISSING
    genes: Dict[str, Any] = MISSING
    episode_seconds: float = MISSING
    trials: int = MISSING
    start_radius: float = MISSING
    dt: float = MISSING
    max_forward: float = MISSING
    max_turn: float = MISSING
    noise: float = MISSING
    history: float = MISSING
    robot_radius: float = MISSING
    robot_mass: float = MISSING
    friction: float = MISSING
    substeps: int = MISSING
    arena_half_size: float = MISSING
    walls: Any = MISSING  # true/false, checked by NeatoProblem (a bool field would take 5 as true)
    stop_speed: float = MISSING
    stall_speed: float = MISSING
    stall_seconds: float = MISSING
    layout: str = MISSING
    arenas_per_space: int = MISSING
    validation_trials: int = MISSING
    validation_seed: int = MISSING
    validation_top: int = MISSING


@dataclass
class WaypointSchema(_NeatoSchema):
    goal: List[float] = MISSING
    goal_tolerance: float = MISSING


@dataclass
class LineupSchema(_NeatoSchema):
    max_start_r2: float = MISSING
    r2_goal: float = MISSING


@dataclass
class TagSchema(_NeatoSchema):
    capture_radius: float = MISSING
    chaser_max_forward: Optional[float] = MISSING
    chaser_max_turn: Optional[float] = MISSING
    runner_max_forward: Optional[float] = MISSING
    runner_max_turn: Optional[float] = MISSING
    fixed_opponent: Any = MISSING  # {role: {gene: value}} or null, checked by TagProblem


def register(cs) -> None:
    cs.store(name="neato_waypoint_schema", node=WaypointSchema)
    cs.store(name="neato_lineup_schema", node=LineupSchema)
    cs.store(name="neato_tag_schema", node=TagSchema)
