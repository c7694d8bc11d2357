# The lattice planner's defaults until 2026-12-18: a turn costs the whole arc its farthest
# body point sweeps (turn_weight 1.0), and paths over 1.5x the straight line are refined.
#   tamp-chairs bench planning --json --config configs/planning/lattice_turns_1.yaml
planner: lattice
planner_options: {refine_ratio: 1.5, search: {turn_weight: 1.0}}
