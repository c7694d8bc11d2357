# The first half of paper.yaml (seeds 0-9), the run behind the README table:
#   tamp-chairs experiment configs/experiments/paper10.yaml --workers 2 --out runs/paper10
name: paper10
seeds: {start: 0, count: 10}
time_limit_s: 300
layouts:
  - ../../domains/school.yaml
  - ../../domains/face_to_face.yaml
  - ../../domains/u_shape.yaml
defaults:
  wholebody: casadi_qp
  wholebody_options: {solver: daqp}
planners:
  - name: paper-0.95
    planner: similarity
    planner_options: {similarity_threshold: 0.95}
    scorer: paper
    motion: {extra_stances: false, map_ranking: false}
    verify: false
  - name: ompl
    planner: ompl
    scorer: paper
    verify: false
  - name: hybrid
    planner: hybrid
    planner_options: {similarity: {similarity_threshold: 0.95}}
    scorer: paper
    verify: false
  - name: lattice
    planner: lattice
    scorer: paper
    verify: false
