# The lattice planner refining every path over 1.1x the straight line on the 2.5 cm map (the
# default refines those over 1.5x): shorter paths, slower planning.
#   tamp-chairs bench planning --json --config configs/planning/lattice_refine_1_1.yaml
planner: lattice
planner_options: {refine_ratio: 1.1}
