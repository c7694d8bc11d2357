# A dense classroom: three rows of three tables with narrow aisles and ten chairs.  The paper's
# local method alone (--planner similarity) deadlocks behind tables here; the hybrid planner
# hands those motions to OMPL.
name: dense
seed: 2
room: {width: 8.0, depth: 8.5}
layout:
  type: school
  origin: [4.0, 3.6]
  rows: 3
  columns: 3
  aisle: 0.6
  row_spacing: 2.3
chairs:
  random: {count: 9, clearance: 0.3}
assignment: auto
robot:
  start: [0.7, 8.0, 0]
