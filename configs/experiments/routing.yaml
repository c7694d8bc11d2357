# Robot time of the plan: the routing sequencer against graph, same planner (lattice) for both,
# on the paper's 60 rooms (three layouts x seeds 0-19), planning only:
#   tamp-chairs experiment configs/experiments/routing.yaml --workers 1 --out runs/routing
# (physics for the routing plans: python scripts/bench_verify.py --all --seeds ... --sequencer routing)
name: routing
seeds: {start: 0, count: 20}
time_limit_s: 300
layouts:
  - ../../domains/school.yaml
  - ../../domains/face_to_face.yaml
  - ../../domains/u_shape.yaml
defaults:
  planner: lattice
  scorer: paper
  wholebody: casadi_qp
  wholebody_options: {solver: daqp}
planners:
  - name: graph
    sequencer: graph
    verify: false
  - name: routing
    sequencer: routing
    verify: false
