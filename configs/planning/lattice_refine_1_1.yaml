# The lattice planner refining every path over 1.1x the straight line on the 2.5 cm map, a
# turn at its cost until 2026-12-18 (turn_weight 1.0).
#   tamp-chairs bench planning --json --config configs/planning/lattice_refine_1_1.yaml
planner: lattice
planner_options: {refine_ratio: 1.1, search: {turn_weight: 1.0}}
