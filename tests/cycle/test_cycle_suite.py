"""The cycle suite (issue 35): the files of examples/cycles/ are what their comments say,
and the committed table (benchmarks/results/cycle_suite.md) names every one of them.

The facts are independent of the readers and planners: the paper's scene and stops as
the paper gives them, the obstacles of examples/work_cell.yaml and examples/shelf.yaml
read as scenarios, forward kinematics by the DH product (`frame_transforms`) and each
tool's TCP typed from its file, PyBullet's own distances, the AUBO-i5's data-sheet limits
and bang-bang times worked out by hand.
"""

from __future__ import annotations

import math
import re
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from aubo_env.cycle.cycle import Cycle
from aubo_env.files.readers import read_mapping
from aubo_env.geometry.obstacles import Sphere
from aubo_env.kinematics.robot import frame_transforms
from aubo_env.scenario.scenario import Scenario

ROOT = Path(__file__).resolve().parents[2]
SUITE = ROOT / "examples" / "cycles"
TABLE = ROOT / "benchmarks" / "results" / "cycle_suite.md"
sys.path.insert(0, str(ROOT / "benchmarks"))
sys.path.insert(0, str(ROOT / "docs" / "_scripts"))

#: Every cycle file of the suite, listed here by hand: a file added without its test fails.
FILES = ("free_joints.yaml", "inspection.yaml", "paper_scene.yaml", "pick_place.yaml", "shelf.yaml",
         "work_cell_two_picks.yaml")
#: The AUBO-i5's data sheet: joints 1-3 at 2.5964 rad/s and 8.65 rad/s^2, 4-6 at 3.1105, 10.37.
VELOCITY = [2.5964] * 3 + [3.1105] * 3
ACCELERATION = [8.65] * 3 + [10.37] * 3
#: The TCP of the gripper in the work cell, pick and place and shelf files: 18 cm out along
#: the flange's z axis; the camera's: 12 cm.
GRIPPER_TCP, CAMERA_TCP = 0.18, 0.12


def load(name: str) -> Cycle:
    """A suite file's cycle, which must load without a warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return Cycle.load(SUITE / name)


def raw(name: str) -> dict:
    return read_mapping(SUITE / name)


def tcp_of(q: np.ndarray, offset: float) -> np.ndarray:
    """The TCP (4, 4) at joints ``q``: the flange by the DH product, then ``offset`` m along
    its z axis."""
    flange = frame_transforms(np.asarray(q, dtype=float))[6]
    return flange @ np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, offset], [0, 0, 0, 1.0]])


# -- the files ------------------------------------------------------------------------------


def test_the_suite_is_these_files_and_each_loads_without_a_warning_and_leaves_nothing_to_a_default():
    assert sorted(p.name for p in SUITE.glob("*.yaml")) == sorted(FILES)
    assert len(FILES) + 1 >= 6  # with examples/cycle.yaml, the six or more
    for name in FILES:
        cycle = load(name)
        assert cycle.defaults() == [], name  # every kind said, every tool's TCP given
        text = (SUITE / name).read_text()
        assert text.startswith("# ") and "Why it exists" in text, f"{name}: no comment saying why"


def test_the_example_cycle_is_referenced_not_copied():
    import cycle_suite

    example = read_mapping(ROOT / "examples" / "cycle.yaml")["cycle"]
    assert all(raw(name)["cycle"] != example for name in FILES)
    assert cycle_suite.suite_files()[-1] == ROOT / "examples" / "cycle.yaml"


def test_the_paper_scene_is_the_papers_sphere_and_stops_with_joint_pass_points():
    cycle, data = load("paper_scene.yaml"), raw("paper_scene.yaml")
    assert cycle.cell.obstacles == (Sphere((0.30, 0.70, 0.20), 0.10),)
    assert cycle.cell.link_radius == 0.05
    stops = [p for p in cycle.points if p.kind == "stop"]
    np.testing.assert_allclose(np.rad2deg(stops[0].q), [45, -90, -15, 50, 60, 15], atol=1e-12)
    np.testing.assert_allclose(np.rad2deg(stops[1].q), [90, -90, 0, 60, 70, 20], atol=1e-12)
    assert any(p.kind == "pass" for p in cycle.points)
    assert all("joints_deg" in point for point in data["cycle"])  # joint space, no pose
    assert not any(leg.lines for leg in cycle.legs)


def test_the_paper_scenes_direct_joint_motion_between_its_stops_collides_in_pybullet():
    """The cycle is not free: PyBullet finds the straight joint motion from the start to the
    goal inside the sphere."""
    from aubo_env.envs.trajectory_env import AuboTrajectoryEnv
    from aubo_env.motion.trajectory import CubicTrajectory

    cycle = load("paper_scene.yaml")
    stops = [p.q for p in cycle.points if p.kind == "stop"]
    env = AuboTrajectoryEnv(scenario=cycle.cell)
    try:
        exact = env.exact_clearances(CubicTrajectory(np.stack(stops[:2]), np.array([1.0])), dt=0.005)
    finally:
        env.close()
    assert exact[0] < 0, exact


def test_the_free_joint_cycle_has_three_pass_points_in_radians_and_nothing_in_the_way():
    cycle, data = load("free_joints.yaml"), raw("free_joints.yaml")
    assert cycle.cell.obstacles == () and cycle.cell.tool is None and cycle.closed
    assert sum(p.kind == "pass" for p in cycle.points) == 3
    assert all("joints" in point for point in data["cycle"])
    # machine A, typed in radians, is -70, -20, 80, 15, 90, 0 deg by hand.
    np.testing.assert_allclose(np.rad2deg(cycle.points[0].q), [-70, -20, 80, 15, 90, 0], atol=3e-3)


def test_the_inspection_pass_is_open_with_pose_pass_points():
    cycle, data = load("inspection.yaml"), raw("inspection.yaml")
    assert not cycle.closed and len(cycle.legs) == 1
    passes = [(p, point) for p, point in zip(cycle.points, data["cycle"], strict=True) if p.kind == "pass"]
    assert len(passes) == 3 and all("pose" in point for _, point in passes)
    for p, point in passes:  # each pass point's joints put the camera at its pose
        np.testing.assert_allclose(tcp_of(p.q, CAMERA_TCP)[:3, 3], point["pose"]["xyz"], atol=1e-9)


@pytest.mark.parametrize("name, scene", [("work_cell_two_picks.yaml", "work_cell.yaml"),
                                         ("shelf.yaml", "shelf.yaml")])
def test_the_work_cell_and_shelf_cycles_use_the_examples_obstacles_and_gripper(name, scene):
    cycle, cell = load(name), Scenario.load(ROOT / "examples" / scene)
    assert cycle.cell.obstacles == cell.obstacles and len(cell.obstacles) >= 6
    assert cycle.cell.tool.shapes == cell.tool.shapes
    np.testing.assert_array_equal(cycle.cell.tool.tcp, cell.tool.tcp)


def test_the_work_cell_cycle_picks_twice_from_the_bin_and_places_twice_on_the_belt():
    cycle = load("work_cell_two_picks.yaml")
    stops = [p for p in cycle.points if p.kind == "stop"]
    assert len(stops) == 4 and all(p.approach > 0 and p.retreat > 0 for p in stops)
    xyz = [p.pose[:3, 3] for p in stops]
    # The bin's floor is a 36 cm square centred on (-0.36, 0.54), turned 30 deg: in its frame
    # each pick lies inside by more than the gripper's half width (4.5 cm).
    turn = np.array([[math.cos(-math.pi / 6), -math.sin(-math.pi / 6)],
                     [math.sin(-math.pi / 6), math.cos(-math.pi / 6)]])
    for pick in (xyz[0], xyz[2]):
        local = turn @ (pick[:2] - [-0.36, 0.54])
        assert np.all(np.abs(local) < 0.18 - 0.045), local
        assert pick[2] + stops[0].approach > 0.25  # the line starts above the bin's walls
    for place in (xyz[1], xyz[3]):  # over the belt (x 0.40-0.70 m), above its top (0.12 m)
        assert 0.40 < place[0] < 0.70 and place[2] > 0.12
    assert not np.allclose(xyz[0], xyz[2]) and not np.allclose(xyz[1], xyz[3])
    assert [p.branch for p in stops] == [1] * 4 and len(cycle.choices) == 1  # named: nothing to probe


def test_the_shelf_cycle_reaches_into_both_compartments_horizontally():
    cycle = load("shelf.yaml")
    stops = [p for p in cycle.points if p.kind == "stop" and p.pose is not None]
    assert len(stops) == 2
    for p, (low, high) in zip(stops, [(0.11, 0.39), (0.41, 0.69)], strict=True):
        tcp = tcp_of(p.q, GRIPPER_TCP)
        np.testing.assert_allclose(tcp[:3, 2], [1, 0, 0], atol=1e-9)  # the tool's z along +x
        assert low < tcp[2, 3] < high and 0.45 < tcp[0, 3] < 0.75  # between boards, inside


#: file, its tool's TCP offset (m), its lines, the world direction of every approach (the
#: files' comments: straight down into a pick or place, straight in along +x into the shelf).
LINED = [("pick_place.yaml", GRIPPER_TCP, 4, (0, 0, -1)),
         ("work_cell_two_picks.yaml", GRIPPER_TCP, 8, (0, 0, -1)),
         ("shelf.yaml", GRIPPER_TCP, 4, (1, 0, 0))]


@pytest.mark.parametrize("name, offset, count, down", LINED)
def test_every_line_runs_along_the_tools_z_axis_and_its_knots_tcp_lies_on_it(name, offset, count, down):
    """By independent FK: every knot of every line puts the TCP within the line's tolerance
    of it, the line is as long as the file says, and it runs along the tool's z axis at the
    stop (in along +z for an approach, out along -z for a retreat), which is the direction
    the file's comment says."""
    cycle = load(name)
    lines = [(leg, line) for leg in cycle.legs for line in leg.lines]
    assert len(lines) == count
    for leg, line in lines:
        stop = cycle.points[line.point]
        axis = tcp_of(stop.q, offset)[:3, 2]
        np.testing.assert_allclose(axis, down, atol=1e-9)
        step = np.asarray(line.end) - np.asarray(line.begin)
        length = stop.approach if line.kind == "approach" else stop.retreat
        assert np.linalg.norm(step) == pytest.approx(length, abs=1e-9)
        np.testing.assert_allclose(step / length, axis if line.kind == "approach" else -axis, atol=1e-9)
        knots = leg.anchors[line.first_knot:line.first_knot + line.segments + 1]
        assert len(knots) >= 2
        for q in knots:
            p = tcp_of(q, offset)[:3, 3]
            t = np.clip(np.dot(p - line.begin, step) / np.dot(step, step), 0.0, 1.0)
            assert np.linalg.norm(p - (line.begin + t * step)) <= line.tolerance
        # the line ends at the stop (approach) or begins there (retreat)
        at_stop = line.end if line.kind == "approach" else line.begin
        np.testing.assert_allclose(tcp_of(stop.q, offset)[:3, 3], at_stop, atol=1e-9)


# -- the benchmark ------------------------------------------------------------------------


def test_strict_means_pybullet_at_its_margins_and_every_line_within_its_tolerance():
    from cycle_suite import is_strict

    clear = np.array([[0.020, 0.030, 0.004], [0.012, 0.025, 0.003]])  # m: obstacle, floor, self
    within = [{"deviation_m": 0.0019, "tolerance_m": 0.002}]
    assert is_strict(clear, 0.001, 0.001, within)
    assert not is_strict(clear, 0.001, 0.001, within + [{"deviation_m": 0.0021, "tolerance_m": 0.002}])
    assert not is_strict(clear, 0.013, 0.001, within)  # the obstacle clearance, 12 mm < 13 mm
    assert not is_strict(clear, 0.001, 0.0035, within)  # the self clearance, 3 mm < 3.5 mm
    assert is_strict(clear, 0.001, 0.001, [])  # no line: the clearances alone


def committed_rows() -> dict[str, dict[str, str]]:
    from doctables import rows

    if not TABLE.is_file():
        pytest.fail(f"{TABLE} is not committed: python benchmarks/run.py --only cycle-suite")
    table = re.search(r"((?:^\|.*\|\n)+)", TABLE.read_text(), re.M).group(1)
    return {re.fullmatch(r"`([^`]+)`", row["cycle"]).group(1): row for row in rows(table.splitlines())}


def test_the_committed_table_names_every_file_of_the_suite_and_the_example():
    import cycle_suite

    named = [f"examples/cycles/{name}" for name in sorted(p.name for p in SUITE.glob("*.yaml"))]
    named.append("examples/cycle.yaml")
    assert [cycle_suite.label(p) for p in cycle_suite.suite_files()] == named
    assert list(committed_rows()) == named


def _bang_bang(distance: float, v: float, a: float) -> float:
    """Rest to rest over ``distance`` rad: a triangle 2 sqrt(D / a) below v^2 / a, else a
    trapezoid D / v + v / a."""
    return 2 * math.sqrt(distance / a) if distance < v * v / a else distance / v + v / a


def _relaxed_by_hand(points: list[tuple[list[float], str]], closed: bool) -> float:
    """The legs' relaxed bounds (s), added: ``points`` (degrees, kind) in order.  Each leg
    runs from stop to stop through its pass points; each joint alone from rest to rest
    through its values, stopping where it turns back (its monotone runs' bang-bang times,
    added); the leg takes its slowest joint's time.  (That the joints pass a knot at one
    instant binds in neither cycle tested here: tests/cycle/test_cycle_bounds.py tests it.)"""
    ring = points + [points[0]] if closed else points
    legs, current = [], [np.deg2rad(ring[0][0])]
    for degrees, kind in ring[1:]:
        current.append(np.deg2rad(degrees))
        if kind == "stop":
            legs.append(current)
            current = [current[-1]]
    total = 0.0
    for leg in legs:
        times = []
        for j in range(6):
            steps = [b[j] - a[j] for a, b in zip(leg, leg[1:], strict=False)]
            runs = [abs(steps[0])]
            for before, step in zip(steps, steps[1:], strict=False):
                if step * before < 0:  # it turns back: a stop, a new run
                    runs.append(abs(step))
                else:
                    runs[-1] += abs(step)
            times.append(sum(_bang_bang(d, VELOCITY[j], ACCELERATION[j]) for d in runs))
        total += max(times)
    return total


@pytest.mark.parametrize("name", ["paper_scene.yaml", "free_joints.yaml"])
def test_the_committed_bounds_of_the_joint_cycles_are_the_hand_computed_ones(name):
    """The joint-space cycles have no branch to choose, so the table's relaxed bound and
    stop-to-stop bound are fixed by the file: worked out here by hand."""
    data = raw(name)
    points = [(p["joints_deg"] if "joints_deg" in p else list(np.rad2deg(p["joints"])), p["kind"])
              for p in data["cycle"]]
    dwell = sum(p.get("dwell_s", 0.0) for p in data["cycle"])
    relaxed = _relaxed_by_hand(points, data["closed"]) + dwell
    stop_to_stop = _relaxed_by_hand([p for p in points if p[1] == "stop"], data["closed"]) + dwell
    row = committed_rows()[f"examples/cycles/{name}"]
    assert float(row["relaxed bound (s)"]) == pytest.approx(relaxed, abs=6e-5)
    assert float(row["stop-to-stop bound (s)"]) == pytest.approx(stop_to_stop, abs=6e-5)


def test_every_committed_cycle_is_strict_with_its_figures_in_their_bounds():
    for name, row in committed_rows().items():
        assert row["strict"] == "yes", name
        cycle_s, relaxed, bound = (float(row[k]) for k in ("cycle (s)", "relaxed bound (s)",
                                                           "stop-to-stop bound (s)"))
        assert bound <= relaxed + 1e-4 <= cycle_s + 2e-4, name  # a bound is a bound
        assert float(row["ratio"]) == pytest.approx(cycle_s / relaxed, abs=6e-4), name
        clearance, margin = map(float, re.fullmatch(r"(-?[\d.]+) \(margin ([\d.]+)\)",
                                                    row["PyBullet min clearance (mm)"]).groups())
        assert clearance >= margin - 0.1, name
        line = row["worst line deviation at 1 ms (mm)"]
        if line != "no line":
            deviation, tolerance = map(float, line.split(" of "))
            assert deviation <= tolerance, name
