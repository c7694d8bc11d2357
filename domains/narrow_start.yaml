# A chair with its backrest close to the south wall: the robot cannot stand behind it (p1), so
# it grasps with one arm, pulls the chair into the open and re-grasps with both arms (the
# paper's rule) before pushing it into its slot.
name: narrow_start
room: {width: 6.0, depth: 5.0}
tables:
  - id: T0
    pose: [4.0, 3.6, 90]          # front (+x of the table) faces north
    slots: [{side: back}]          # the seat faces north, pushed in from the south
chairs:
  - {id: c0, pose: [1.6, 0.95, 90]}  # facing north, backrest 0.7 m from the wall
assignment: {c0: T0.back}
robot: {start: [1.0, 4.0, 0]}
