"""Fly-by zones (aubo_env.cycle.zones): the keys and their refusals, the zone's geometry
by hand, the episode's verdict, and planned passages re-measured independently: the
flange by the URDF's own joint chain (tests/helpers.py::urdf_flange), every 1 ms."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from helpers import three_point_cycle, urdf_chain, urdf_flange

from aubo_env.cycle.cycle import resolve_cycle
from aubo_env.cycle.episode import CycleEpisode
from aubo_env.cycle.zones import ZONE_SLACK
from aubo_env.motion.trajectory import bang_bang_time

CHAIN = urdf_chain()
#: The URDF's base_link lies this far (m) below the DH base the cycle's poses are in
#: (tests/export/test_export_frames.py).
BASE_LINK_Z = 0.0235
HOME_DEG = [45, -90, -15, 50, 60, 15]
OVER_DEG = [70, -70, -10, 55, 65, 18]


def _pose_of(q_deg) -> dict:
    from scipy.spatial.transform import Rotation

    pose = urdf_flange(np.deg2rad(q_deg), CHAIN)
    rpy = Rotation.from_matrix(pose[:3, :3]).as_euler("xyz", degrees=True)
    return {"xyz": (pose[:3, 3] - [0, 0, BASE_LINK_Z]).tolist(), "rpy_deg": rpy.tolist()}


def zone_cycle(**over) -> dict:
    """The three-point cycle (free space) with its pass point given as the flange's pose."""
    data = three_point_cycle()
    data["cycle"][1] = {"name": "over", "pose": _pose_of(OVER_DEG), "kind": "pass", **over}
    return data


def _flange_distance(a_deg, b_deg) -> float:
    pa, pb = (urdf_flange(np.deg2rad(q), CHAIN)[:3, 3] for q in (a_deg, b_deg))
    return float(np.linalg.norm(pa - pb))


@pytest.mark.parametrize("data, words", [
    (zone_cycle(zone=-0.01), r"cycle\[1\] \(over\)\.zone must be a non-negative number \(m\), got -0\.01"),
    (zone_cycle(zone="2 cm"), r"cycle\[1\] \(over\)\.zone must be a non-negative number \(m\), got '2 cm'"),
    (zone_cycle(zone=0.02, zone_joints_deg=2), r"cycle\[1\] \(over\): give zone .* or zone_joints_deg"),
    (zone_cycle(zone_deg=10), r"cycle\[1\] \(over\)\.zone_deg = 10 is the orientation tolerance of a zone: "
                              r"give zone \(m\) too"),
    (zone_cycle(zone=0.02, zone_deg=0), r"cycle\[1\] \(over\)\.zone_deg must be above 0 and below 180"),
    (zone_cycle(zone=0.02, zone_deg=180), r"cycle\[1\] \(over\)\.zone_deg must be above 0 and below 180"),
    (zone_cycle(zone_joints_deg=3), r"cycle\[1\] \(over\)\.zone_joints_deg is for a point given by joint"),
])
def test_bad_zone_keys_are_refused_naming_the_point(data, words):
    with pytest.raises(ValueError, match=words):
        resolve_cycle(data)


def test_a_zone_on_a_stop_or_on_joint_angles_is_refused_with_the_right_key():
    data = three_point_cycle()
    data["cycle"][2]["zone_joints_deg"] = 2
    with pytest.raises(ValueError, match=r"cycle\[2\] \(place\): zone_joints_deg = 2 belongs to a pass "
                                         "point"):
        resolve_cycle(data)
    data = three_point_cycle()
    data["cycle"][1]["zone"] = 0.02
    with pytest.raises(ValueError, match=r"cycle\[1\] \(over\)\.zone = 0\.02 m is a TCP distance, for a pose "
                                         r"point; .* give zone_joints_deg"):
        resolve_cycle(data)


def test_a_zone_that_reaches_the_next_point_or_its_zone_is_refused():
    """The flange distance from the pass point to home, by the URDF's chain: a zone just
    beyond it is refused naming both points and the distance, one just inside accepted.
    Two pass points whose zones overlap (each alone well inside) are refused."""
    gap = min(_flange_distance(OVER_DEG, HOME_DEG), _flange_distance(OVER_DEG, [90, -90, 0, 60, 70, 20]))
    resolve_cycle(zone_cycle(zone=gap - 0.01))
    with pytest.raises(ValueError, match=rf"cycle\[1\] \(over\): its zone \({gap + 0.01:g} m\) overlaps "
                                         rf"cycle\[[02]\] \((home|place)\), {gap:.4g} m away; .* ABB and UR"):
        resolve_cycle(zone_cycle(zone=gap + 0.01))
    second = [72, -68, -10, 55, 65, 18]
    apart = _flange_distance(OVER_DEG, second)
    data = zone_cycle(zone=0.6 * apart)
    data["cycle"].insert(2, {"name": "over2", "pose": _pose_of(second), "kind": "pass", "zone": 0.6 * apart})
    with pytest.raises(ValueError, match=r"cycle\[1\] \(over\): its zone .* overlaps cycle\[2\] \(over2\)'s "
                                         rf"zone, {apart:.4g} m away"):
        resolve_cycle(data)
    data["cycle"][2]["zone"] = data["cycle"][1]["zone"] = 0.4 * apart
    resolve_cycle(data)


def test_a_joint_zone_wider_than_the_gap_to_its_neighbour_is_refused():
    gap = float(np.abs(np.subtract(OVER_DEG, HOME_DEG)).max())  # 25 deg on joint 1
    data = three_point_cycle()
    data["cycle"][1]["zone_joints_deg"] = gap + 1
    with pytest.raises(ValueError, match=rf"cycle\[1\] \(over\): its zone \({gap + 1:g} deg\) overlaps "
                                         r"cycle\[[02]\]"):
        resolve_cycle(data)


def _zone(data):
    cycle = resolve_cycle(data)
    (zone,) = [z for leg in cycle.legs for z in leg.zones.values()]
    return cycle, zone


def test_the_zone_measures_by_hand():
    """Turning joint 1 (the base, about z) by d moves the flange on a circle of its radius
    rho from the axis: 2 rho sin(d / 2), and turns it by d; turning joint 6 (about the
    flange's own axis) moves it not at all, and turns it by d."""
    _, zone = _zone(zone_cycle(zone=0.05))
    flange = urdf_flange(zone.center, CHAIN)
    rho = float(np.hypot(*flange[:2, 3]))
    for joint, distance in ((0, lambda d: 2 * rho * np.sin(d / 2)), (5, lambda d: 0.0)):
        for d in (0.01, 0.04, -0.03):
            q = zone.center.copy()
            q[joint] += d
            assert zone.distance(q) == pytest.approx(distance(abs(d)), abs=1e-9)
            assert zone.turn(q) == pytest.approx(abs(d), abs=1e-7)
            by_hand = max(distance(abs(d)) / 0.05, abs(d) / np.deg2rad(5))
            assert zone.ratio(q) == pytest.approx(by_hand, abs=1e-6)


def test_each_joint_alone_at_its_box_edge_stays_within_the_zone_and_the_limits():
    """The box a zone gives the search: each joint alone at +-1 uses at most ZONE_SLACK of
    the zone (to first order: within 1% more), and never passes a joint limit (a pass point
    2 deg from joint 6's limit of 175 deg moves at most 2 deg that way)."""
    _, zone = _zone(zone_cycle(zone=0.05))
    for j in range(6):
        for sign in (-1, 1):
            q = zone.center.copy()
            q[j] += sign * zone.scale[j]
            assert zone.ratio(q) <= ZONE_SLACK * 1.01
    data = three_point_cycle()
    data["cycle"][1]["joints_deg"] = [70, -70, -10, 55, 65, 173]
    data["cycle"][1]["zone_joints_deg"] = 5
    _, zone = _zone(data)
    assert zone.scale[5] == pytest.approx(np.deg2rad(2.0))
    assert np.allclose(zone.scale[:5], ZONE_SLACK * np.deg2rad(5))


def test_the_episode_holds_a_zoned_knot_within_its_zone():
    """Zone values 0: the leg is the exact pass's, bit for bit.  Else the knot moves, and the
    leg is feasible exactly when the knot's flange, by the URDF's chain, uses at most
    ZONE_SLACK of the zone."""
    exact = CycleEpisode(resolve_cycle(zone_cycle()))
    zoned = CycleEpisode(resolve_cycle(zone_cycle(zone=0.05, zone_deg=10)))
    rng = np.random.default_rng(5)
    block = rng.uniform(-0.2, 0.2, (64, exact.layouts[0].size))
    moves = rng.uniform(-1, 1, (64, 6)) * rng.uniform(0, 3, (64, 1))
    out = zoned.evaluate_leg(0, np.hstack([block, np.zeros((64, 6))]))
    assert np.array_equal(out["cost"], exact.evaluate_leg(0, block)["cost"])
    out = zoned.evaluate_leg(0, np.hstack([block, np.clip(moves, -1, 1)]))
    layout = zoned.layouts[0]
    (anchor,) = layout.zone_anchors
    knots, _ = layout.decode(np.hstack([block, np.clip(moves, -1, 1)]), zoned.config, zoned.cycle.cell.limits)
    center = urdf_flange(layout.leg.anchors[anchor], CHAIN)
    ratios = []
    for q in knots[:, layout.anchor_knot[anchor]]:
        pose = urdf_flange(q, CHAIN)
        turn = np.arccos(np.clip((np.trace(center[:3, :3].T @ pose[:3, :3]) - 1) / 2, -1, 1))
        ratios.append(max(np.linalg.norm(pose[:3, 3] - center[:3, 3]) / 0.05, turn / np.deg2rad(10)))
    ratios = np.array(ratios)
    assert np.allclose(out["zone_ratio"], ratios, atol=1e-6)
    assert (ratios > ZONE_SLACK).any() and (ratios < ZONE_SLACK).any()
    assert not out["feasible"][ratios > ZONE_SLACK + 1e-6].any()


def test_the_relaxed_bound_leaves_a_zoned_knot_out():
    """The pass point turns joint 4 back (50 -> 55 -> 60 deg is monotone, but joint 2's
    -90 -> -70 -> -90 turns): exact, the bound adds both runs; zoned, it is the stops' own
    rest-to-rest bound."""
    exact = resolve_cycle(three_point_cycle())
    data = three_point_cycle()
    data["cycle"][1]["zone_joints_deg"] = 3
    zoned = resolve_cycle(data)
    limits = zoned.cell.limits
    home, place = np.deg2rad(HOME_DEG), np.deg2rad([90, -90, 0, 60, 70, 20])
    assert zoned.relaxed_bounds()[0] == pytest.approx(bang_bang_time(home, place, limits.velocity,
                                                                      limits.acceleration))
    assert exact.relaxed_bounds()[0] > zoned.relaxed_bounds()[0] + 0.1


@pytest.fixture(scope="module")
def zoned_plan():
    from optimizers.planning.cycle_planner import plan_cycle

    return plan_cycle(zone_cycle(zone=0.03), budget=600, seed=0, progress=False)


def test_a_planned_pose_zone_is_passed_within_it_at_1_ms(zoned_plan):
    """The plan's own passage, and every 1 ms sample of the leg by the URDF's chain: the
    closest lies within the zone, its orientation within 5 deg there."""
    plan = zoned_plan
    (record,) = plan.zones
    assert record["within"] and record["kind"] == "pose"
    center = urdf_flange(plan.cycle.legs[0].anchors[1], CHAIN)
    t = np.arange(0.0, plan.trajectory.legs[0].duration, 0.001)
    q, _, _ = plan.trajectory.legs[0].sample(t)
    poses = np.array([urdf_flange(x, CHAIN) for x in q])
    distance = np.linalg.norm(poses[:, :3, 3] - center[:3, 3], axis=1)
    turn = np.arccos(np.clip((np.einsum("ij,nij->n", center[:3, :3], poses[:, :3, :3]) - 1) / 2, -1, 1))
    ratio = np.maximum(distance / 0.03, turn / np.deg2rad(5))
    k = int(np.argmin(ratio))
    assert distance[k] <= 0.03 and np.rad2deg(turn[k]) <= 5.0
    assert record["sampled_ratio"] == pytest.approx(ratio[t <= record["sampled_t_s"] + 0.01].min(), abs=1e-6)
    pass_t = next(t_s for t_s, i in plan.trajectory.events if i == 1)
    at_pass = urdf_flange(plan.trajectory.legs[0].sample(np.array([pass_t]))[0][0], CHAIN)
    assert np.linalg.norm(at_pass[:3, 3] - center[:3, 3]) == pytest.approx(record["distance_m"], abs=1e-6)
    assert record["distance_m"] <= ZONE_SLACK * 0.03


def test_a_planned_joint_zone_is_passed_within_it():
    from optimizers.planning.cycle_planner import plan_cycle

    data = three_point_cycle()
    data["cycle"][1]["zone_joints_deg"] = 4
    plan = plan_cycle(data, budget=600, seed=0, progress=False)
    pass_t = next(t_s for t_s, i in plan.trajectory.events if i == 1)
    q = plan.trajectory.sample(np.array([pass_t]))[0][0]
    assert np.rad2deg(np.abs(q - np.deg2rad(OVER_DEG)).max()) <= 4 * ZONE_SLACK + 1e-9
    assert plan.zones[0]["within"]


def test_a_cycle_whose_zone_fails_the_1_ms_recheck_is_not_written(monkeypatch, zoned_plan):
    import optimizers.planning.cycle_planner as cycle_planner

    measure = cycle_planner.sampled_zone_passages

    def strict(*args, **kwargs):  # a zone a tenth as wide
        return [{**r, "within": r["sampled_ratio"] <= 0.1} for r in measure(*args, **kwargs)]

    monkeypatch.setattr(cycle_planner, "sampled_zone_passages", strict)
    with pytest.raises(cycle_planner.PlanningError, match=r"cycle\[1\] \(over\) misses its zone: .* the "
                                                          "cycle is not written"):
        cycle_planner.plan_cycle(zone_cycle(zone=0.03), budget=600, seed=0, progress=False)


def test_a_zoned_cycle_writes_its_passages(tmp_path, zoned_plan):
    import json

    from optimizers.report.cycle_outputs import cycle_summary, write_cycle_outputs

    write_cycle_outputs(copy.copy(zoned_plan), tmp_path, plots=False)
    record = json.loads((tmp_path / "result.json").read_text())
    (zone,) = record["zones"]
    assert zone["name"] == "over" and zone["zone_m"] == 0.03 and zone["within"]
    assert record["points"][1]["zone_m"] == 0.03
    assert "zone of over: passed" in cycle_summary(zoned_plan)
