# The shelf of examples/shelf.yaml (its boards, walls and gripper, copied exactly): the
# arm takes a part from the lower compartment and puts it in the one above, reaching in
# horizontally.  The gripper's z axis points along +x, into the shelf, so each approach
# runs 12 cm straight in along it and each retreat straight back out, within 2 mm.  A
# home beside the shelf closes the cycle.  Metres, degrees, seconds.  Why it exists:
# lines between boards 28 cm apart (tight on both sides of the tool), a horizontal tool
# (lines not vertical), and free sections that must leave one compartment and enter
# the next round a board's edge.
name: shelf, lower to upper compartment
tool:
  name: parallel gripper
  tcp: {xyz: [0, 0, 0.18]}
  shapes:
    - {type: box, center: [0, 0, 0.07], size: [0.09, 0.05, 0.12]}
    - {type: box, center: [0.03, 0, 0.155], size: [0.012, 0.02, 0.05]}
    - {type: box, center: [-0.03, 0, 0.155], size: [0.012, 0.02, 0.05]}
cycle:
  - {name: home, joints_deg: [-45, 10, 110, -70, -90, 90], kind: stop}     # TCP at (0.33, -0.50, 0.38) m, beside the shelf
  - {name: pick, pose: {xyz: [0.66, -0.10, 0.25], rpy_deg: [0, 90, 0]}, kind: stop, dwell_s: 0.3,
     approach: 0.12, retreat: 0.12, events: [close_gripper]}                  # s, m, m
  - {name: place, pose: {xyz: [0.66, 0.10, 0.55], rpy_deg: [0, 90, 0]}, kind: stop, dwell_s: 0.3,
     approach: 0.12, retreat: 0.12, events: [open_gripper]}
closed: true
obstacles:
  # Boards (30 cm deep, 60 cm wide, 2 cm thick): clear compartments 0.11-0.39 and 0.41-0.69 m.
  - {type: box, center: [0.60, 0.0, 0.10], size: [0.30, 0.64, 0.02]}
  - {type: box, center: [0.60, 0.0, 0.40], size: [0.30, 0.64, 0.02]}
  - {type: box, center: [0.60, 0.0, 0.70], size: [0.30, 0.64, 0.02]}
  # Side walls and the back.
  - {type: box, center: [0.60, 0.31, 0.40], size: [0.30, 0.02, 0.62]}
  - {type: box, center: [0.60, -0.31, 0.40], size: [0.30, 0.02, 0.62]}
  - {type: box, center: [0.76, 0.0, 0.40], size: [0.02, 0.64, 0.62]}
