# The default's cheap turns, refining every path over 1.1x the straight line (the default
# refines those over 1.2x): every path that may be over 1.1x the best is refined.
#   tamp-chairs bench planning --json --config configs/planning/lattice_turns_cheap_1_1.yaml
planner: lattice
planner_options: {refine_ratio: 1.1}
