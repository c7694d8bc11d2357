# Face-to-face layout: one island of two rows of four tables pushed together back to back,
# one seat per table, people facing each other across the island.
name: face_to_face
seed: 0
room: {width: 10.0, depth: 8.0, wall_thickness: 0.1}
furniture:
  chair: {width: 0.5, depth: 0.5, height: 0.9, seat_height: 0.47}
  table: {depth: 0.7, width: 1.2, height: 0.7}
  slot_insertion: 0.25
layout:
  type: face_to_face
  origin: [5.0, 4.0]
  columns: 4
  aisle: 0.3
chairs:
  random: {count: 8, clearance: 0.4}
assignment: auto
robot:
  start: [0.8, 7.2, 0.0]
