# As execute.yaml, with the one-hand margin back to 5 cm (motion.one_arm_margin; default 8 cm),
# closed loop only (the open-loop contrast is in execute.yaml).
# The paper's 60 rooms (three layouts x seeds 0-19) planned with the default lattice planner,
# then each plan executed in SAPIEN open loop and closed loop under the same seeded
# disturbances (configs/disturbances/realistic.yaml, drawn from the trial's seed).
#   tamp-chairs experiment configs/experiments/execute_margin5.yaml --workers 2 --out runs/execute-margin5
name: execute-margin5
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
  - name: lattice-onearm5
    planner: lattice
    scorer: paper
    motion: {one_arm_margin: 0.05}
    verify: false
execute:
  disturbances: ../disturbances/realistic.yaml
  modes: [closed_loop]
