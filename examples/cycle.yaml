# The README's work cell (examples/work_cell.yaml: the same gripper, bin, conveyor, column
# and wall) as one closed cycle: from home, over the bin, straight down 8 cm to the part,
# dwell 0.3 s to grip, straight up 8 cm, over the conveyor, straight down 8 cm, dwell
# 0.3 s to release, straight up, and home again.  "pass" points are flown through: the
# arm does not stop there.  Poses are the gripper's TCP (between the finger tips), tool
# pointing down; metres, degrees, seconds.
name: work cell cycle
tool:
  name: parallel gripper
  tcp: {xyz: [0, 0, 0.18], rpy_deg: [0, 0, 0]}      # between the finger tips
  shapes:
    - {type: box, center: [0, 0, 0.07], size: [0.09, 0.05, 0.12]}        # the body
    - {type: box, center: [0.03, 0, 0.155], size: [0.012, 0.02, 0.05]}   # the fingers
    - {type: box, center: [-0.03, 0, 0.155], size: [0.012, 0.02, 0.05]}
cycle:
  - {name: home, joints_deg: [85, 5, 60, -35, 90, 115], kind: stop}
  - {name: above pick, pose: {xyz: [-0.36, 0.54, 0.32], rpy_deg: [180, 0, 30]}, kind: pass}
  - {name: pick, pose: {xyz: [-0.36, 0.54, 0.06], rpy_deg: [180, 0, 30]}, kind: stop, dwell_s: 0.3,
     approach: 0.08, retreat: 0.08}
  - {name: above place, pose: {xyz: [0.55, -0.10, 0.32], rpy_deg: [180, 0, 90]}, kind: pass}
  - {name: place, pose: {xyz: [0.55, -0.10, 0.16], rpy_deg: [180, 0, 90]}, kind: stop, dwell_s: 0.3,
     approach: 0.08, retreat: 0.08}
closed: true
obstacles:
  # The conveyor in front: a belt 1.2 m long, 30 cm wide, its top 12 cm up.
  - {type: box, center: [0.55, 0.0, 0.06], size: [0.30, 1.20, 0.12]}
  # The bin at the left: four 1 cm walls, 25 cm high, round a 36 x 36 cm floor.
  #   (the bin's centre is (-0.36, 0.54), its sides turned 30 deg about z)
  - {type: box, center: [-0.204, 0.630, 0.125], size: [0.01, 0.36, 0.25], rpy_deg: [0, 0, 30]}
  - {type: box, center: [-0.516, 0.450, 0.125], size: [0.01, 0.36, 0.25], rpy_deg: [0, 0, 30]}
  - {type: box, center: [-0.450, 0.696, 0.125], size: [0.36, 0.01, 0.25], rpy_deg: [0, 0, 30]}
  - {type: box, center: [-0.270, 0.384, 0.125], size: [0.36, 0.01, 0.25], rpy_deg: [0, 0, 30]}
  # A column of the cell's frame, between the bin and the conveyor.
  - {type: cylinder, center: [0.30, 0.42, 0.60], radius: 0.04, length: 1.20}
  # The wall behind the arm: everything beyond x = -0.60 m.
  - {type: plane, point: [-0.60, 0.0, 0.0], normal: [1, 0, 0]}
