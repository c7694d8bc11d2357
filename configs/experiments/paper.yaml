# The paper's evaluation (Sec. V): three layouts x 20 random chair placements.  The paper's
# method (similarity planner, Eq. 1 posture scorer, the candidates p1..p3 only) at
# observation-point thresholds 0.95 and 0.85, against the hybrid planner (similarity, OMPL on
# deadlock, the robot's extra grasp stances after p1..p3) and the hybrid planner with the
# improved posture scorer.  No physics verification (set `verify: true` per planner).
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
    motion: {extra_stances: false}
    verify: false
  - name: paper-0.85
    planner: similarity
    planner_options: {similarity_threshold: 0.85}
    scorer: paper
    motion: {extra_stances: false}
    verify: false
  - name: hybrid
    planner: hybrid
    planner_options: {similarity: {similarity_threshold: 0.95}}
    scorer: paper
    verify: false
  - name: hybrid-clearance
    planner: hybrid
    planner_options: {similarity: {similarity_threshold: 0.95}}
    scorer: clearance
    verify: false
