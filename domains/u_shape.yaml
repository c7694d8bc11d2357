# U-shape layout: four tables along the bottom and two up each side, seats on the outside.
name: u_shape
seed: 0
room: {width: 10.0, depth: 8.0, wall_thickness: 0.1}
furniture:
  chair: {width: 0.5, depth: 0.5, height: 0.9, seat_height: 0.47}
  table: {depth: 0.7, width: 1.2, height: 0.7}
  slot_insertion: 0.25
layout:
  type: u_shape
  origin: [5.0, 2.5]          # middle of the bottom row [m]
  base: 4
  arms: 2
  seats: outside
chairs:
  random: {count: 8, clearance: 0.4}
assignment: auto
robot:
  start: [0.8, 7.2, 0.0]
