# The paper's rooms executed closed loop with no disturbance: the plans' own outcome, with no
# replan expected (the plain check, `python scripts/bench_verify.py --all`, is the open loop).
#   tamp-chairs experiment configs/experiments/execute_none.yaml --workers 2 --out runs/execute-none
name: execute-none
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
  disturbances: ../disturbances/none.yaml
  modes: [closed_loop]
