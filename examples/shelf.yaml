# A shelf of 28 cm compartments in front of the AUBO-i5, reached with the gripper held
# horizontally (metres, degrees).  Boards 2 cm thick with 28 cm clear between them, side
# walls and a back wall; the arm moves a part from the lower compartment to the one above.
name: shelf
tool:
  name: parallel gripper
  tcp: {xyz: [0, 0, 0.18]}
  shapes:
    - {type: box, center: [0, 0, 0.07], size: [0.09, 0.05, 0.12]}
    - {type: box, center: [0.03, 0, 0.155], size: [0.012, 0.02, 0.05]}
    - {type: box, center: [-0.03, 0, 0.155], size: [0.012, 0.02, 0.05]}
start_pose: {xyz: [0.66, 0.0, 0.25], rpy_deg: [0, 90, 0]}     # tool axis along +x, in the lower compartment
goal_pose: {xyz: [0.66, 0.0, 0.50], rpy_deg: [0, 90, 0]}      # the compartment above
obstacles:
  # Boards (30 cm deep, 60 cm wide, 2 cm thick): clear compartments 0.11-0.39 and 0.41-0.69 m.
  - {type: box, center: [0.60, 0.0, 0.10], size: [0.30, 0.64, 0.02]}
  - {type: box, center: [0.60, 0.0, 0.40], size: [0.30, 0.64, 0.02]}
  - {type: box, center: [0.60, 0.0, 0.70], size: [0.30, 0.64, 0.02]}
  # Side walls and the back.
  - {type: box, center: [0.60, 0.31, 0.40], size: [0.30, 0.02, 0.62]}
  - {type: box, center: [0.60, -0.31, 0.40], size: [0.30, 0.02, 0.62]}
  - {type: box, center: [0.76, 0.0, 0.40], size: [0.02, 0.64, 0.62]}
