"""The 1 ms re-check of a planned cycle's approach and retreat lines and its fly-by zones,
as the planner runs it before it writes anything (`optimizers.planning.cycle_planner`).

* A line: the TCP's largest distance from it every ``dt`` s of its part of the leg,
  against its tolerance.
* A zone (`aubo_env.cycle.zones`): the plan's own passage, at its knot's instant, and
  the closest ``dt`` sample between the fixed knots before and after it; both within the
  zone.
"""

from __future__ import annotations

import numpy as np

from aubo_env.cycle.cycle import Cycle
from aubo_env.cycle.episode import distance_to_segment, leg_knot
from aubo_env.cycle.legs import Leg, tcp_positions
from aubo_env.geometry.tool import tcp_frame
from aubo_env.motion.trajectory import CubicTrajectory


def sampled_deviation(leg: Leg, line, trajectory: CubicTrajectory, tcp: np.ndarray, dt: float = 0.001,
                      smooth_stops: bool = False) -> tuple[float, int]:
    """The TCP's largest distance (m) from ``line`` (one of ``leg``'s) every ``dt`` s of
    that part of the leg's ``trajectory``, and the number of samples (``smooth_stops`` as in
    `leg_knot`)."""
    t0 = trajectory.breakpoints[leg_knot(leg, line.first_knot, trajectory, smooth_stops)]
    t1 = trajectory.breakpoints[leg_knot(leg, line.first_knot + line.segments, trajectory, smooth_stops)]
    t = np.append(np.arange(t0, t1, dt), t1)
    q, _, _ = trajectory.sample(t)
    return float(distance_to_segment(tcp_positions(q, tcp), line.begin, line.end).max()), len(t)


def sampled_line_deviations(cycle: Cycle, legs: list[CubicTrajectory], dt: float = 0.001) -> list[dict]:
    """Every approach and retreat line: the TCP's largest distance from it (m) every ``dt``
    s of its part of the motion, with its tolerance."""
    tcp = tcp_frame(cycle.cell.tool)
    out = []
    for leg, traj in zip(cycle.legs, legs, strict=True):
        for line in leg.lines:
            deviation, samples = sampled_deviation(leg, line, traj, tcp, dt, cycle.cell.limits.smooth_stops)
            out.append({"point": line.point, "kind": line.kind, "leg": leg.index, "deviation_m": deviation,
                        "tolerance_m": line.tolerance, "samples": samples,
                        "within": deviation <= line.tolerance})
    return out


def sampled_zone_passages(cycle, legs: list, dt: float = 0.001) -> list[dict]:
    """Every zone's passage, re-checked: the plan's own (at its knot's instant) and the
    closest 1 ms sample between the fixed knots before and after it (the least zone
    ratio, `Zone.ratio`): its TCP distance (m) and turn (deg), or joint deviation (deg)."""
    smooth = cycle.cell.limits.smooth_stops
    out = []
    for leg, traj in zip(cycle.legs, legs, strict=True):
        for anchor, zone in sorted(leg.zones.items()):
            knot = leg_knot(leg, anchor, traj, smooth)
            t_knot = float(traj.breakpoints[knot])
            t0 = float(traj.breakpoints[leg_knot(leg, anchor - 1, traj, smooth)])
            t1 = float(traj.breakpoints[leg_knot(leg, anchor + 1, traj, smooth)])
            t = np.append(np.arange(t0, t1, dt), t1)
            q, _, _ = traj.sample(t)
            ratios = zone.ratio(q)
            best = int(np.argmin(ratios))
            at_knot = traj.knots[knot]
            record = {"point": zone.point, "leg": leg.index, "kind": zone.kind, "t_s": t_knot,
                      "ratio": float(zone.ratio(at_knot)), "sampled_t_s": float(t[best]),
                      "sampled_ratio": float(ratios[best]), "samples": len(t)}
            if zone.kind == "pose":
                record.update(zone_m=zone.radius, zone_deg=float(np.rad2deg(zone.angle)),
                              distance_m=float(zone.distance(at_knot)),
                              turn_deg=float(np.rad2deg(zone.turn(at_knot))),
                              sampled_distance_m=float(zone.distance(q[best])),
                              sampled_turn_deg=float(np.rad2deg(zone.turn(q[best]))))
            else:
                record.update(zone_joints_deg=float(np.rad2deg(zone.angle)),
                              deviation_deg=float(np.rad2deg(np.abs(at_knot - zone.center).max())),
                              sampled_deviation_deg=float(np.rad2deg(np.abs(q[best] - zone.center).max())))
            record["within"] = bool(record["ratio"] <= 1.0 and record["sampled_ratio"] <= 1.0)
            out.append(record)
    return out
