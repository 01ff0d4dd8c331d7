# evoframework: strategy x problem x evaluator, composed by Hydra.
#   python -m evoframework strategy=ga problem=gantry campaign.generations=40 seed=3
# Every key is documented in docs/configuration.md.
defaults:
  - run_schema
  - strategy: ga
  - problem: gantry
  - evaluator: inprocess
  - callbacks: default
  - logger: none
  - _self_
  - experiment: null  # a preset pairing strategy, problem and settings (conf/experiment/), applied last
  - override hydra/job_logging: evoframework  # run.log in the run folder

seed: 0               # fixes the whole run: strategy RNG and problem draws
resume: null          # a run folder to continue from its checkpoint
progress: auto        # live progress bar: auto (only on a terminal), on, off
plot:                 # figures (fitness.png, the replay's plot); plot=false writes none
  x: generations      # fitness.png's x axis: generations or evaluations (BIPOP: evaluations)
  format: png         # png, pdf or svg
  dpi: 150
video: true           # render the replay to replay.mp4 / trajectories.gif (needs replay)
replay: true          # re-run the winner at the end (tracking/trajectory plots)

campaign:
  generations: 60             # generation limit
  convergence_threshold: null # stop at the first individual better than this
  checkpoint_every: 1         # generations between full checkpoints (and one at the end); each one between is in checkpoint.evo.log
  max_failed_fraction: 1.0    # stop when this share of a generation failed (1.0: only when all did)
  max_evaluations: null       # evaluation budget: stop after the generation that reaches it
  max_seconds: null           # wall-time budget in seconds

hydra:
  help:
    app_name: evoframework
    header: |-
      evoframework: evolve robot controllers in simulation.
      Usage: python -m evoframework [group=option ...] [key=value ...]   (-m for sweeps)
      Run the winner again: python -m evoframework.replay RUN_FOLDER
    footer: |-
      Every key: docs/configuration.md. Full tracebacks: HYDRA_FULL_ERROR=1.
  job:
    chdir: false
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}_${hydra:runtime.choices.strategy}_${hydra:runtime.choices.problem}_${evo_run_id:}
  sweep:
    dir: multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}_${evo_run_id:}
    subdir: ${hydra.job.num}
  callbacks:
    run_folder_guard:     # notes which folders existed before Hydra makes the run folder
      _target_: evoframework.runfolder.RunFolderGuard
    sweep_summary:
      _target_: evoframework.sweep.SweepSummary
