# A chair in the way (issue 15).  c1 stands in a pocket between three boxes (west, north,
# east), facing east: it can be grasped only from its south side, and c0 stands there.  c0's
# own slot, at table T0 just south, is pushed into from where c1 stands, so c0 cannot be
# arranged first either.  The sequencer parks c0 on a free spot out of the way (action
# `park`), arranges c1, then takes c0 from the spot to its slot: c0's slot is filled last.
name: chair_in_the_way
seed: 0
room: {width: 6.0, depth: 6.0}
tables:
  - {id: T0, pose: [3.0, 1.15, 90], slots: [{side: front}]}
  - {id: T1, pose: [5.0, 4.9, 90], slots: [{side: back}]}
obstacles:
  - {id: box_w, shape: box, size: [0.3, 0.6], pose: [2.45, 2.6, 0], height: 0.9}
  - {id: box_n, shape: box, size: [0.8, 0.3], pose: [3.0, 3.12, 0], height: 0.9}
  - {id: box_e, shape: box, size: [0.3, 0.6], pose: [3.55, 2.6, 0], height: 0.9}
chairs:
  - {id: c0, pose: [2.7, 1.9, 0]}
  - {id: c1, pose: [3.0, 2.6, 0]}
assignment: {c0: T0.front, c1: T1.back}
robot: {start: [0.8, 4.0, 0]}
