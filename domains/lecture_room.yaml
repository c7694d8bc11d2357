# A lecture room: L-shaped (the north-east corner is another room), two round pillars, a
# cabinet along the west wall and a door in the east wall whose swing must stay clear.
name: lecture_room
seed: 0
room:
  outline: [[0, 0], [12, 0], [12, 6], [8, 6], [8, 9], [0, 9]]
  wall_thickness: 0.1
layout:
  type: school
  origin: [4.2, 3.2]
  rows: 2
  columns: 3
  aisle: 0.9
  row_spacing: 2.6
obstacles:
  - {id: pillar_w, shape: cylinder, radius: 0.25, pose: [2.0, 6.6, 0], height: 2.5}
  - {id: pillar_e, shape: cylinder, radius: 0.25, pose: [8.8, 3.4, 0], height: 2.5}
  - {id: cabinet, shape: box, size: [0.5, 1.6], pose: [0.25, 3.2, 0], height: 1.8}
keep_clear:
  - {id: door, pose: [11.45, 1.6, 0], size: [1.1, 1.2]}   # the door swings into the room
chairs:
  random: {count: 6, clearance: 0.4}
assignment: auto
robot:
  start: [6.5, 8.0, 0.0]
