# Two chairs: c1 stands right in front of slot T0.front, where c0 belongs; c1 belongs at T1.
# The naive order (nearest chair first, sequencer "greedy") takes c0 first and cannot stow it;
# the dependency graph (sequencer "graph") moves c1 out of the way first.
name: order_matters
room: {width: 7.0, depth: 5.0}
tables:
  - id: T0
    pose: [3.0, 1.0, 90]
    slots: [{side: front}]
  - id: T1
    pose: [5.6, 1.0, 90]
    slots: [{side: front}]
chairs:
  - {id: c0, pose: [1.8, 3.6, 0]}
  - {id: c1, pose: [3.0, 2.05, 0]}
assignment: {c0: T0.front, c1: T1.front}
robot: {start: [0.8, 4.3, 0]}
