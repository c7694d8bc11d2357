# A slot in a pocket whose mouth (0.6 m between cab_n and cab_e) the robot passes alone but
# not with a chair: the chair given TP.front fails, naming the pocket (README, targets).
#   tamp-chairs solve docs/rooms/held_pocket.yaml --no-verify
name: held_pocket
seed: 0
room: {width: 10.0, depth: 8.0, wall_thickness: 0.1}
layout:
  type: school
  origin: [4.0, 3.0]
  rows: 2
  columns: 3
  aisle: 0.9
  row_spacing: 2.6
  seats_per_side: 1
tables:
  - id: TP
    pose: [9.0, 1.0, 90]
    slots:
      - {side: front, offset: 0.0}
obstacles:
  - {id: cab_w, shape: box, size: [0.4, 3.0], pose: [7.6, 1.5, 0], height: 1.8}
  - {id: cab_n, shape: box, size: [1.0, 0.4], pose: [8.3, 3.2, 0], height: 1.8}
  - {id: cab_e, shape: box, size: [0.55, 0.4], pose: [9.675, 3.2, 0], height: 1.8}
chairs:
  random: {count: 7, clearance: 0.4, region: [0.5, 4.5, 7.0, 7.5]}
assignment: auto
robot:
  start: [0.8, 7.2, 0.0]
