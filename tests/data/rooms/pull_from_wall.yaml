name: along_wall_single
room: {width: 6.0, depth: 6.0}
tables:
  - {id: T0, pose: [1.2, 3.0, 90], slots: [{side: back}]}
chairs:
  - {id: c0, pose: [2.4, 5.70, -90]}
obstacles:
  - {id: n0, shape: box, size: [0.5, 0.5], pose: [1.8, 5.70, 0], height: 0.9}
  - {id: n1, shape: box, size: [0.5, 0.5], pose: [3.0, 5.70, 0], height: 0.9}
assignment: {c0: T0.back}
robot: {start: [0.8, 4.5, 0]}
