# A pick-and-place cell for the AUBO-i5 with a parallel gripper (metres, degrees; z up
# from the table the arm stands on, which is the floor z = 0 of every scenario).
# The arm takes a part out of a bin at its left and puts it on a conveyor in front of
# it; a column of the cell's frame stands between the two, a wall behind the arm.
# Both ends are poses of the gripper's tool centre point (between the finger tips),
# tool pointing down; their joint angles come from the analytic inverse kinematics, on
# the branches that plan the fastest motion unless `ik_branch` names them.  No
# `link_radius`: the arm is checked as its own shape (capsules fitted to AUBO's meshes).
name: work cell
tool:
  name: parallel gripper
  tcp: {xyz: [0, 0, 0.18], rpy_deg: [0, 0, 0]}      # between the finger tips
  shapes:
    - {type: box, center: [0, 0, 0.07], size: [0.09, 0.05, 0.12]}        # the body
    - {type: box, center: [0.03, 0, 0.155], size: [0.012, 0.02, 0.05]}   # the fingers
    - {type: box, center: [-0.03, 0, 0.155], size: [0.012, 0.02, 0.05]}
start_pose: {xyz: [-0.36, 0.54, 0.06], rpy_deg: [180, 0, 30]}    # the part, in the bin
goal_pose: {xyz: [0.55, -0.10, 0.16], rpy_deg: [180, 0, 90]}     # on the conveyor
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
