# The README's work cell (the obstacles and gripper of examples/work_cell.yaml, copied
# exactly) running a steady two-part cycle: two parts out of the bin, from two places
# in it, onto the conveyor at two places along the belt.  No home: the cycle closes on
# the first pick, as a cell in production does.  Each pick goes straight down 20 cm
# into the bin (from 2 cm above its 25 cm walls, as the gripper must clear them) and
# straight back up; each place 8 cm down and up.  Poses are the gripper's TCP, tool
# pointing down; metres, degrees, seconds.  Every pose names its branch (`ik_branch: 1`,
# the same elbow and wrist at every point), as a cell's programmer fixes them; left to
# the planner, its branch probes over four near ties cost twenty times the search.
# Why it exists: four legs and eight lines in a cluttered cell, long lines inside walls
# (a line is the whole clearance problem there), and the column between bin and belt on
# every leg.
name: work cell, two picks
tool:
  name: parallel gripper
  tcp: {xyz: [0, 0, 0.18], rpy_deg: [0, 0, 0]}      # between the finger tips
  shapes:
    - {type: box, center: [0, 0, 0.07], size: [0.09, 0.05, 0.12]}        # the body
    - {type: box, center: [0.03, 0, 0.155], size: [0.012, 0.02, 0.05]}   # the fingers
    - {type: box, center: [-0.03, 0, 0.155], size: [0.012, 0.02, 0.05]}
cycle:
  - {name: pick A, pose: {xyz: [-0.40, 0.50, 0.06], rpy_deg: [180, 0, 30]}, kind: stop, dwell_s: 0.3,
     ik_branch: 1, approach: 0.22, retreat: 0.22, events: [close_gripper]}
  - {name: place A, pose: {xyz: [0.55, -0.25, 0.16], rpy_deg: [180, 0, 90]}, kind: stop, dwell_s: 0.3,
     ik_branch: 1, approach: 0.08, retreat: 0.08, events: [open_gripper]}
  - {name: pick B, pose: {xyz: [-0.31, 0.59, 0.06], rpy_deg: [180, 0, 30]}, kind: stop, dwell_s: 0.3,
     ik_branch: 1, approach: 0.22, retreat: 0.22, events: [close_gripper]}
  - {name: place B, pose: {xyz: [0.55, 0.10, 0.16], rpy_deg: [180, 0, 90]}, kind: stop, dwell_s: 0.3,
     ik_branch: 1, approach: 0.08, retreat: 0.08, events: [open_gripper]}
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
