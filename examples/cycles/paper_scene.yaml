# The paper's scene as a closed cycle given in joint space (radians would go under
# `joints:`; here degrees, under `joints_deg:`).  One sphere, O = (0.30, 0.70, 0.20) m,
# R = 0.10 m, and every link a capsule of radius 0.05 m, as in the paper.  The stops are
# the paper's start and goal; the straight joint motion between them runs through the
# sphere, so each leg must go round it.  On the way out a taught pass point says how,
# as a cell engineer teaches a detour by hand: over the sphere (the TCP 0.52 m up).  The
# way back has no pass point: the planner must find its own way round.  Why it exists:
# one leg held to a taught detour, one leg where the obstacle alone shapes the path (the
# relaxed bound ignores obstacles, so that leg shows the price of going round), with no
# pose and no line, so it tests the joint-space path alone.
name: paper scene, joint pass points
link_radius: 0.05                                    # m, every link
obstacles:
  - {type: sphere, center: [0.30, 0.70, 0.20], radius: 0.10}   # m
cycle:
  - {name: start, joints_deg: [45, -90, -15, 50, 60, 15], kind: stop}
  - {name: over the sphere, joints_deg: [67, -70, -10, 55, 65, 18], kind: pass}
  - {name: goal, joints_deg: [90, -90, 0, 60, 70, 20], kind: stop, dwell_s: 0.2}   # s
closed: true
