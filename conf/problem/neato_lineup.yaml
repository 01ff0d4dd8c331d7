# Seed 001 (Project Nevo) line-up (collinear) task: three Neatos on a circle of
# radius 5 (starts redrawn while already nearly in line, R^2 > 0.5) must form a
# line; one genome drives all three. Fitness = -mean over time of R^2 of the
# total-least-squares (PCA) line through the three positions, averaged over the
# trials (minimised). Keys: docs/problems-neato.md.
defaults:
  - neato_lineup_schema
  - _self_

_target_: evoframework.problems.neato.LineupProblem
controller: per_robot24    # per_robot24 (linear, each robot its own) | shared12 (quadratic, shared)
robots: 3
gene_bounds: [-20.0, 20.0]
genes: {}
episode_seconds: 20.0
trials: 3
start_radius: 5.0          # [m]
max_start_r2: 0.5          # redraw starts above this R^2
r2_goal: 0.99              # R^2 at or above it with every robot slower than stop_speed: TASK_GOAL_REACHED
# robot dynamics (seed 001)
dt: 0.1
max_forward: 0.3
max_turn: 2.5132741228718345  # 0.8*pi
noise: 0.1
history: 0.1
robot_radius: 0.165
robot_mass: 3.5
friction: 0.5
substeps: 1
# arena and completion
arena_half_size: 10.0
walls: false
stop_speed: 0.01
stall_speed: 0.001
stall_seconds: 2.0
layout: stacked
arenas_per_space: 32
