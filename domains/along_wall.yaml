# Eight chairs in a row against the north wall, backs to the wall, 0.1 m apart (issue 15):
# no stance of p1..p3 nor any extra stance fits beside or behind a chair.  The robot stands
# at a chair's front, one hand on the top of the backrest over the seat, and pulls it out
# (action `pull`), then grasps it as usual and pushes it into its slot.
name: along_wall
room: {width: 9.0, depth: 7.0}
tables:
  - {id: T0, pose: [1.5, 1.2, 90], slots: [{side: back, offset: 0.0}]}
  - {id: T1, pose: [3.5, 1.2, 90], slots: [{side: back}]}
  - {id: T2, pose: [5.5, 1.2, 90], slots: [{side: back}]}
  - {id: T3, pose: [7.5, 1.2, 90], slots: [{side: back}]}
  - {id: T4, pose: [1.5, 3.6, 90], slots: [{side: back}]}
  - {id: T5, pose: [3.5, 3.6, 90], slots: [{side: back}]}
  - {id: T6, pose: [5.5, 3.6, 90], slots: [{side: back}]}
  - {id: T7, pose: [7.5, 3.6, 90], slots: [{side: back}]}
chairs:
  - {id: c0, pose: [2.4, 6.70, -90]}
  - {id: c1, pose: [3.0, 6.70, -90]}
  - {id: c2, pose: [3.6, 6.70, -90]}
  - {id: c3, pose: [4.2, 6.70, -90]}
  - {id: c4, pose: [4.8, 6.70, -90]}
  - {id: c5, pose: [5.4, 6.70, -90]}
  - {id: c6, pose: [6.0, 6.70, -90]}
  - {id: c7, pose: [6.6, 6.70, -90]}
assignment: auto
robot: {start: [0.8, 5.0, 0]}
