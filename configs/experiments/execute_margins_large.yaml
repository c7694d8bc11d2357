# Can the one-hand margin shrink once the loop is closed, in the larger rooms where it costs?
# Generated school rooms of 16 and 32 chairs, seeds 0-1, each planned with the one-hand margin
# at its default (8 cm) and at 5 cm, then executed closed loop under realistic disturbances.
#   tamp-chairs experiment configs/experiments/execute_margins_large.yaml --workers 2 --out runs/execute-margins-large
name: execute-margins-large
seeds: [0, 1]
time_limit_s: 900
layouts:
  - {generate: school, chairs: [16, 32]}
defaults:
  wholebody: casadi_qp
  wholebody_options: {solver: daqp}
planners:
  - name: lattice-onearm8
    planner: lattice
    scorer: paper
    verify: false
  - name: lattice-onearm5
    planner: lattice
    scorer: paper
    motion: {one_arm_margin: 0.05}
    verify: false
execute:
  disturbances: ../disturbances/realistic.yaml
  modes: [closed_loop]
