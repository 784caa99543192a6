# A pick-and-place cell for the AUBO-i5 (metres, degrees; z up from the table the arm
# stands on, which is the floor z = 0 of every scenario).
# The arm takes a part out of a bin at its left and puts it on a conveyor in front of
# it; a column of the cell's frame stands between the two, a wall behind the arm.
# The goal is given as the flange pose above the conveyor (tool pointing down); its
# joint angles come from the analytic inverse kinematics, on the branch that plans the
# fastest motion unless `ik_branch` names one.
name: work cell
start_pose: {xyz: [-0.36, 0.54, 0.30], rpy_deg: [180, 0, 0]}    # above the part in the bin
goal_pose: {xyz: [0.55, -0.10, 0.32], rpy_deg: [180, 0, 90]}    # above the conveyor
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
