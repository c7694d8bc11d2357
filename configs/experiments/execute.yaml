# The paper's 60 rooms (three layouts x seeds 0-19) planned with the default lattice planner,
# then each plan executed in SAPIEN open loop and closed loop under the same seeded
# disturbances (configs/disturbances/realistic.yaml, drawn from the trial's seed).
#   tamp-chairs experiment configs/experiments/execute.yaml --workers 2 --out runs/execute
name: execute
seeds: {start: 0, count: 20}
time_limit_s: 600
layouts:
  - ../../domains/school.yaml
  - ../../domains/face_to_face.yaml
  - ../../domains/u_shape.yaml
defaults:
  wholebody: casadi_qp
  wholebody_options: {solver: daqp}
planners:
  - name: lattice
    planner: lattice
    scorer: paper
    verify: false
execute:
  disturbances: ../disturbances/realistic.yaml
  modes: [open_loop, closed_loop]
