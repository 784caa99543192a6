# A pick and place in open space: a parallel gripper, no obstacle, the table the arm
# stands on (z = 0) the only thing to miss.  Metres, degrees, seconds.  The part lies on
# the table to the right of the arm; it goes to a fixture 10 cm high at the left.  Each
# pose is the gripper's TCP (between the finger tips), tool pointing down, so every
# approach and retreat runs straight up and down along the tool's z axis, within 2 mm.
# Why it exists: pose pass points and lines with a tool, and nothing else, so the time
# the lines cost is plain (a line is driven at the speed its straightness allows).
name: open-space pick and place
tool:
  name: parallel gripper
  tcp: {xyz: [0, 0, 0.18], rpy_deg: [0, 0, 0]}      # m: between the finger tips
  shapes:
    - {type: box, center: [0, 0, 0.07], size: [0.09, 0.05, 0.12]}        # the body
    - {type: box, center: [0.03, 0, 0.155], size: [0.012, 0.02, 0.05]}   # the fingers
    - {type: box, center: [-0.03, 0, 0.155], size: [0.012, 0.02, 0.05]}
obstacles: []
cycle:
  - {name: home, joints_deg: [0, -10, 80, 0, 90, 0], kind: stop}
  - {name: above pick, pose: {xyz: [0.40, -0.35, 0.30], rpy_deg: [180, 0, 0]}, kind: pass}
  - {name: pick, pose: {xyz: [0.40, -0.35, 0.03], rpy_deg: [180, 0, 0]}, kind: stop,
     dwell_s: 0.25, approach: 0.10, retreat: 0.10, events: [close_gripper]}   # s, m, m
  - {name: above place, pose: {xyz: [0.30, 0.45, 0.35], rpy_deg: [180, 0, 90]}, kind: pass}
  - {name: place, pose: {xyz: [0.30, 0.45, 0.13], rpy_deg: [180, 0, 90]}, kind: stop,
     dwell_s: 0.25, approach: 0.10, retreat: 0.10, events: [open_gripper]}
closed: true
