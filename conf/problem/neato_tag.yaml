# Seed 001 (Project Nevo) tag: a chaser and a runner Neato start on a circle of
# radius 3 (random angles and headings) for 20 s. Team genome: chaser.{a1,b1,a2,b2}
# then runner.{a1,b1,a2,b2} (linear4 each; the chaser steers towards the runner,
# the runner away from the chaser). Score = Euclidean distance; caught within
# capture_radius (TASK_GOAL_REACHED, episode stops). fitness/chaser = mean distance,
# fitness/runner = -mean distance (both minimised). Use with strategy=coevolution.
# Keys: docs/problems-neato.md (Tag).
defaults:
  - neato_tag_schema
  - _self_

_target_: evoframework.problems.neato.TagProblem
controller: linear4
gene_bounds: [-20.0, 20.0] # bounds of every gene ...
genes: {}                  # ... unless overridden here by team name, e.g. {runner.b1: [0.0, 20.0]}
episode_seconds: 20.0
trials: 2                  # random starts per evaluation (the same for every team of a generation)
start_radius: 3.0          # [m]
capture_radius: 0.5        # [m] centre-to-centre; robots touch at 0.33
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
arena_half_size: 10.0      # 3 m + 20 s x 0.3 m/s = 9 m: nobody leaves the square
walls: false
stop_speed: 0.01
stall_speed: 0.001
stall_seconds: 2.0
# engine layout
layout: stacked
arenas_per_space: 32
