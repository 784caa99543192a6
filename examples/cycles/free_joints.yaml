# A free-space cycle in joint space: no obstacle, no tool, the floor only.  A sweep of
# the base joint through 150 deg and back, as a machine-tending arm swings between two
# machines, with three taught pass points (radians, under `joints:`) and a dwell of
# 0.5 s at the far machine.  Why it exists: with nothing in the way the relaxed bound is
# nearly reachable, so this cycle measures how close the planner gets to it when pass
# points bend the path (joints 2 to 5 turn back at them; the base's swing is
# the slowest joint, so it sets the bound).
name: free space, three pass points
obstacles: []
cycle:
  - {name: machine A, joints: [-1.2217, -0.3491, 1.3963, 0.2618, 1.5708, 0.0], kind: stop}      # rad
  - {name: lift, joints: [-0.6981, -0.1745, 1.0472, 0.0873, 1.5708, 0.3491], kind: pass}
  - {name: over the middle, joints: [0.2618, -0.0873, 0.8727, 0.0, 1.3963, 0.6981], kind: pass}
  - {name: machine B, joints: [1.3963, -0.4363, 1.4835, 0.3491, 1.5708, 1.0472], kind: stop,
     dwell_s: 0.5}                                                                               # s
  - {name: low return, joints: [0.1745, -0.6109, 1.7453, 0.5236, 1.7453, 0.5236], kind: pass}
closed: true
