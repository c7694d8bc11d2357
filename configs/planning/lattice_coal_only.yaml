# The lattice planner with its coal shortcuts but no 2.5 cm refinement, a turn at its cost
# until 2026-12-18 (turn_weight 1.0).
#   tamp-chairs bench planning --json --config configs/planning/lattice_coal_only.yaml
planner: lattice
planner_options: {refine_ratio: null, search: {turn_weight: 1.0}}
