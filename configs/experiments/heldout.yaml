# The paper's three layouts on seeds 20-39, which no tuning looked at, with the default hybrid
# planner (no physics verification).
#   tamp-chairs experiment configs/experiments/heldout.yaml --workers 2 --out runs/heldout
name: heldout
seeds: {start: 20, count: 20}
time_limit_s: 300
layouts:
  - ../../domains/school.yaml
  - ../../domains/face_to_face.yaml
  - ../../domains/u_shape.yaml
planners:
  - name: hybrid
    planner: hybrid
    verify: false
