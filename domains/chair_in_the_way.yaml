# A chair in the way (issue 15).  c1 stands between two boxes, facing table T0, 0.4 m in front
# of T0's slot: it can be grasped only from behind (p1), and c0 stands there.  c0 belongs in
# that slot of T0, which it can only be pushed into from where c1 stands, so c0 cannot be
# arranged first either.  The sequencer parks c0 on a free spot out of the way (action
# `park`), arranges c1, then takes c0 from the spot to its slot: c0's slot is filled last.
name: chair_in_the_way
seed: 0
room: {width: 6.0, depth: 6.0}
tables:
  - {id: T0, pose: [3.0, 3.6, 90], slots: [{side: back}]}
  - {id: T1, pose: [1.2, 1.0, 90], slots: [{side: front}]}
obstacles:
  - {id: box_w, shape: box, size: [0.3, 0.8], pose: [2.35, 2.8, 0], height: 0.9}
  - {id: box_e, shape: box, size: [0.3, 0.8], pose: [3.65, 2.8, 0], height: 0.9}
chairs:
  - {id: c0, pose: [3.0, 2.1, 0]}
  - {id: c1, pose: [3.0, 2.85, 90]}
assignment: {c0: T0.back, c1: T1.front}
robot: {start: [0.8, 4.5, 0]}
