# The lattice planner with its coal shortcuts but no 2.5 cm refinement:
#   tamp-chairs bench planning --json --config configs/planning/lattice_coal_only.yaml
planner: lattice
planner_options: {refine_ratio: null}
