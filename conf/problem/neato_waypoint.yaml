# Seed 001 (Project Nevo) waypoint task: one Neato starts on a circle of radius 5
# with a random heading and drives to the origin for 30 s; fitness = mean
# distance to the goal over the episode (minimised), averaged over the trials.
# Keys: docs/problems-neato.md.
defaults:
  - neato_waypoint_schema
  - _self_

_target_: evoframework.problems.neato.WaypointProblem
controller: linear4        # linear4 (a1 b1 a2 b2) | quadratic6 (a1 b1 c1 a2 b2 c2)
gene_bounds: [-20.0, 20.0] # bounds of every gene ...
genes: {}                  # ... unless overridden here, e.g. {a2: [0.0, 20.0]}
episode_seconds: 30.0
trials: 4                  # random starts per evaluation (the same for the whole generation)
start_radius: 5.0          # [m]
goal: [0.0, 0.0]
goal_tolerance: 0.1        # [m] within it the task is done (TASK_GOAL_REACHED)
# robot dynamics (seed 001)
dt: 0.1                    # control tick [s] (10 Hz)
max_forward: 0.3           # [m/s], no reverse
max_turn: 2.5132741228718345  # 0.8*pi [rad/s]
noise: 0.1                 # packet-drop probability and command noise U[1-noise, 1+noise]
history: 0.1               # velocity smoothing: v = history*v + (1-history)*command
robot_radius: 0.165        # [m]
robot_mass: 3.5            # [kg]
friction: 0.5
substeps: 1                # pymunk steps per control tick
# arena and completion
arena_half_size: 10.0      # [m]; leaving the square is a CRITICAL_FAILURE (NaN fitness)
walls: false               # true: static walls on the square instead
stop_speed: 0.01           # [m/s]
stall_speed: 0.001         # [m/s, rad/s] below both for stall_seconds: CONVERGED_TO_INCOMPLETE_GOAL
stall_seconds: 2.0
# engine layout
layout: stacked            # stacked: <=32 arenas per pymunk Space, masks | spread: one Space, arenas far apart
arenas_per_space: 32
