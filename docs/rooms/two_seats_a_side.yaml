# face_to_face with two seats a side at its 1.2 m tables: two seats of a side close each
# other, so the automatic assignment fills one of each pair (README, Seats of one table).
#   tamp-chairs solve docs/rooms/two_seats_a_side.yaml
name: two_seats_a_side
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
  seats_per_side: 2
chairs:
  random: {count: 8, clearance: 0.4}
assignment: auto
robot:
  start: [0.8, 7.2, 0.0]
