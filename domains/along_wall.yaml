# Eight chairs in a row against the north wall, backs to the wall (5 cm from it), 0.1 m apart
# (issue 15): no stance of p1..p3 nor any extra stance fits beside or behind a chair.  The
# robot stands at a chair's front, one hand on the top of the backrest over the seat, backs
# away and pulls the chair into the open (action `pull`), then grasps it as usual and pushes
# it into its slot.  The tables are those of school.yaml.
name: along_wall
seed: 0
room: {width: 10.0, depth: 8.0, wall_thickness: 0.1}
furniture:
  chair: {width: 0.5, depth: 0.5, height: 0.9, seat_height: 0.47}
  table: {depth: 0.7, width: 1.2, height: 0.7}
  slot_insertion: 0.25
layout:
  type: school
  origin: [5.0, 3.0]
  rows: 2
  columns: 4
  aisle: 0.9
  row_spacing: 2.6
chairs:
  - {id: c0, pose: [2.9, 7.70, -90]}
  - {id: c1, pose: [3.5, 7.70, -90]}
  - {id: c2, pose: [4.1, 7.70, -90]}
  - {id: c3, pose: [4.7, 7.70, -90]}
  - {id: c4, pose: [5.3, 7.70, -90]}
  - {id: c5, pose: [5.9, 7.70, -90]}
  - {id: c6, pose: [6.5, 7.70, -90]}
  - {id: c7, pose: [7.1, 7.70, -90]}
assignment: auto
robot:
  start: [0.8, 6.0, 0.0]
