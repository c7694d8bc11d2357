# Smoke test of the experiment machinery: two layouts x two seeds x two planners (8 trials,
# a minute or two on two cores).
#   tamp-chairs experiment configs/experiments/smoke.yaml --workers 2 --out runs/smoke
name: smoke
seeds: [0, 1]
time_limit_s: 120
layouts:
  - ../../domains/face_to_face.yaml
  - ../../domains/school.yaml
planners:
  - name: paper-0.95
    planner: similarity
    planner_options: {similarity_threshold: 0.95}
    scorer: paper
  - name: hybrid
    planner: hybrid
    scorer: paper
