# The lecture room known only from its occupancy map (map.yaml + map.pgm, as map_server reads
# them): walls, pillars and the cabinet are the map's occupied cells, the missing corner of the
# L is unknown (read as occupied).  The map was made with
#   python scripts/domain_to_map.py domains/lecture_room.yaml --out domains/from_map/map.yaml
# Tables, chairs and the door's keep-clear region stay in this file.
name: lecture_from_map
seed: 0
room: {map: map.yaml}
layout:
  type: school
  origin: [4.2, 3.2]
  rows: 2
  columns: 3
  aisle: 0.9
  row_spacing: 2.6
keep_clear:
  - {id: door, pose: [11.45, 1.6, 0], size: [1.1, 1.2]}
chairs:
  random: {count: 6, clearance: 0.4}
assignment: auto
robot:
  start: [6.5, 8.0, 0.0]
