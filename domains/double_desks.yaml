# A school layout of double desks (issue 15): two rows of four 1.6 m desks facing the board at
# y = 0, two seats each on the desk's north side (16 chairs), chairs scattered at random, some
# of them between the front row and the south wall.  The two seats of a desk block each
# other's one-arm stow postures: the graph sequencer fills them in the order that leaves the
# later seat a stow approach, and parks or pulls the chairs that stand in the way.
name: double_desks
seed: 0
room: {width: 12.0, depth: 8.5, wall_thickness: 0.1}
furniture:
  chair: {width: 0.5, depth: 0.5, height: 0.9, seat_height: 0.47}
  table: {depth: 0.7, width: 1.6, height: 0.7}
  slot_insertion: 0.25
layout:
  type: school
  origin: [6.0, 3.4]
  rows: 2
  columns: 4
  seats_per_side: 2
  aisle: 1.0
  row_spacing: 2.8
chairs:
  random: {count: 16, clearance: 0.4}
assignment: auto
robot:
  start: [0.8, 7.6, 0.0]
