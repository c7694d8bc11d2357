# How planning time grows with the number of chairs: generated school rooms (one-seat tables in
# rows, chairs scattered around them; see tamp_chairs.experiments.rooms) of 4 to 48 chairs.
#   tamp-chairs experiment configs/experiments/scaling.yaml --workers 2 --out runs/scaling
name: scaling
seeds: [0, 1, 2]
time_limit_s: 600
layouts:
  - {generate: school, chairs: [4, 8, 16, 24, 32, 48]}
planners:
  - name: lattice
    planner: lattice
    scorer: paper
