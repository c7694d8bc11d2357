# Chair c_in stands inside a closed square of ten tables: no stance of the robot around it can
# be reached (the robot does not fit under a table top, and the tables touch).  A planner on the
# configuration-space map proves that at once and names the enclosing tables; the two chairs
# outside are arranged, and the exit status is 1.
name: enclosed
room: {width: 7.0, depth: 6.5}
tables:
  # south and north rows: the table's front (+x) faces north
  - {id: S0, pose: [1.6, 1.35, 90]}
  - {id: S1, pose: [2.8, 1.35, 90]}
  - {id: S2, pose: [4.0, 1.35, 90]}
  - {id: N0, pose: [1.6, 4.45, 90], slots: [{side: front}]}
  - {id: N1, pose: [2.8, 4.45, 90], slots: [{side: front}]}
  - {id: N2, pose: [4.0, 4.45, 90]}
  # west and east columns: the table's front faces east
  - {id: W0, pose: [1.35, 2.3, 0]}
  - {id: W1, pose: [1.35, 3.5, 0]}
  - {id: E0, pose: [4.25, 2.3, 0], slots: [{side: front}]}
  - {id: E1, pose: [4.25, 3.5, 0]}
chairs:
  - {id: c_in, pose: [2.8, 2.9, 0]}
  - {id: c0, pose: [6.0, 1.0, 90]}
  - {id: c1, pose: [5.8, 3.2, 0]}
assignment: {c_in: N1.front, c0: E0.front, c1: N0.front}
robot: {start: [6.0, 5.6, 0]}
