# The paper's evaluation (Sec. V): three layouts x 20 random chair placements.  The paper's
# method (similarity planner, Eq. 1 posture scorer, the candidates p1..p3 only, straight-line
# candidate ranking) against OMPL alone, the hybrid planner (similarity, OMPL on deadlock) and
# the lattice planner on the configuration-space map (the default), the last three with the
# robot's extra grasp stances after p1..p3.  No physics verification (set `verify: true` per
# planner; `python scripts/bench_verify.py --all --seeds $(seq 0 19)` verifies the default).
#   tamp-chairs experiment configs/experiments/paper.yaml --workers 2 --out runs/paper
name: paper
seeds: {start: 0, count: 20}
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
