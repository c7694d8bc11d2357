# The lattice planner without its coal shortcuts and its 2.5 cm refinement, a turn at its
# cost until 2026-12-18 (turn_weight 1.0): the plans of commit 4fbf3ae.
#   tamp-chairs bench planning --json --config configs/planning/lattice_before.yaml
planner: lattice
planner_options: {coal_shortcuts: false, refine_ratio: null, search: {turn_weight: 1.0}}
