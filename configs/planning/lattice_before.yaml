# The lattice planner without its coal shortcuts and its 2.5 cm refinement (the plans of
# commit 4fbf3ae):  tamp-chairs bench planning --json --config configs/planning/lattice_before.yaml
planner: lattice
planner_options: {coal_shortcuts: false, refine_ratio: null}
