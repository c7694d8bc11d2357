# A chair with its backrest 0.45 m from the south wall: none of p1, p2, p3 fits behind it (the
# robot is 0.72 m long).  The robot takes it from one of its extra stances beside the chair,
# pulls it into the open, re-grasps into p1..p3 and pushes it into its slot.
name: against_wall
room: {width: 6.0, depth: 5.0}
tables:
  - id: T0
    pose: [4.0, 3.6, 90]          # front (+x of the table) faces north
    slots: [{side: back}]          # the seat faces north, pushed in from the south
chairs:
  - {id: c0, pose: [2.0, 0.70, 90]}  # facing north, backrest 0.45 m from the wall
assignment: {c0: T0.back}
robot: {start: [1.0, 4.0, 0]}
