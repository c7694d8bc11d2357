# One chair in the open, the robot beside it: the physics check of a side push alone.
name: side_push_open
room: {width: 5.0, depth: 5.0}
tables:
  - {id: T0, pose: [1.0, 0.8, 90], slots: [{side: front}]}
chairs:
  - {id: c0, pose: [2.5, 3.0, 90]}
assignment: {c0: T0.front}
robot: {start: [1.5, 3.0, 0]}
