# School (classroom) layout: two rows of four tables facing the board at y = 0.
# One seat per table, on the table's north side.  Chairs start scattered at random.
name: school
seed: 0
room: {width: 10.0, depth: 8.0, wall_thickness: 0.1}
furniture:
  chair: {width: 0.5, depth: 0.5, height: 0.9, seat_height: 0.47}
  table: {depth: 0.7, width: 1.2, height: 0.7}
  slot_insertion: 0.25        # how far the chair's front goes under the table top [m]
layout:
  type: school
  origin: [5.0, 3.0]          # centre of the block of tables [m]
  rows: 2
  columns: 4
  aisle: 0.9                  # gap between tables of a row [m]
  row_spacing: 2.6            # between row centres [m]: room behind each seat to push a chair in
chairs:
  random: {count: 8, clearance: 0.4}
assignment: auto
robot:
  start: [0.8, 7.2, 0.0]      # [x m, y m, yaw deg]
