# An open inspection pass: a camera on the flange (its optical centre 12 cm out along
# the flange's z axis) looks down at a part on the table from three view points,
# flown through without stopping, from a start stop to an end stop.  The cycle does
# not close (`closed: false`): the next job begins at the end.  Poses are the camera's
# (the TCP), looking down; metres, degrees.  Why it exists: pose pass points (the
# planner solves their inverse kinematics and chooses branches), an open chain, and a
# tool shape near the part's fixture.
name: inspection pass, open
tool:
  name: camera
  tcp: {xyz: [0, 0, 0.12], rpy_deg: [0, 0, 0]}          # m: the optical centre
  shapes:
    - {type: cylinder, center: [0, 0, 0.05], radius: 0.04, length: 0.10}   # the housing
obstacles:
  # The part's fixture on the table: a block 20 x 20 x 10 cm.
  - {type: box, center: [0.50, 0.0, 0.05], size: [0.20, 0.20, 0.10]}
cycle:
  - {name: start, pose: {xyz: [0.30, -0.40, 0.40], rpy_deg: [180, 0, 0]}, kind: stop}
  - {name: view left, pose: {xyz: [0.50, -0.15, 0.30], rpy_deg: [160, 0, 0]}, kind: pass}
  - {name: view top, pose: {xyz: [0.50, 0.0, 0.32], rpy_deg: [180, 0, 0]}, kind: pass}
  - {name: view right, pose: {xyz: [0.50, 0.15, 0.30], rpy_deg: [-160, 0, 0]}, kind: pass}
  - {name: end, pose: {xyz: [0.30, 0.40, 0.40], rpy_deg: [180, 0, 0]}, kind: stop}
closed: false
