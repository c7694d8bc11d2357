# The paper's local method alone (vector similarity, no OMPL fallback), for its reversals per
# move (the issue's "no coils": fewer than 0.5 per move on the paper rooms).
#   tamp-chairs bench planning --json --config configs/planning/similarity.yaml
planner: similarity
