"""Cycle files read rightly (issue 39): units a file cannot mean, defaults said aloud, legs
that no budget can plan refused up front.

The facts are independent of the readers: the AUBO-i5's own limits and reach from its data
sheet, degrees converted by hand, the geometry of examples/cycle.yaml worked out from the
file (heights, line lengths), forward kinematics by the DH product.
"""

from __future__ import annotations

import copy
import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from aubo_env.cycle.cycle import Cycle, resolve_cycle
from aubo_env.cycle.point_keys import ARM_REACH
from aubo_env.files.readers import read_mapping

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "cycle.yaml"
#: The example's home, 85, 5, 60, -35, 90, 115 deg, typed in radians (issue 39's file).
HOME_RAD = [1.4835, 0.0873, 1.0472, -0.6109, 1.5708, 2.0071]


def example() -> dict:
    """examples/cycle.yaml's mapping: home (0), above pick (1, pass), pick (2, stop, 8 cm
    approach and retreat, its TCP at z = 0.06 m), above place (3, pass), place (4)."""
    return copy.deepcopy(read_mapping(EXAMPLE))


def quiet(data: dict) -> Cycle:
    """The cycle, which must not warn."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return resolve_cycle(data)


# -- 1. one plausibility rule for every angle in degrees ------------------------------------


def test_radians_under_a_cycle_points_joints_deg_warn_naming_the_point_and_stay_degrees():
    data = example()
    data["cycle"][0]["joints_deg"] = HOME_RAD
    with pytest.warns(UserWarning, match=r"^cycle\[0\] \(home\)\.joints_deg = \[1\.4835, .*look like radians"
                                         r".*read as degrees.*Give radians as joints: instead$"):
        cycle = resolve_cycle(data)
    # Read as degrees, as the key says: 1.4835 deg is 0.025892 rad, by hand.
    np.testing.assert_allclose(cycle.points[0].q, [v * math.pi / 180 for v in HOME_RAD], rtol=1e-15)
    assert cycle.points[0].q[0] == pytest.approx(0.025892, abs=1e-6)


def _in_cycle(place: str, values: list) -> tuple[dict, str]:
    """A cycle with ``values`` (degrees) at one place an angle can stand, and that place's key."""
    data = example()
    if place == "joints_deg":
        data["cycle"][0]["joints_deg"] = values * 2
        return data, r"cycle\[0\] \(home\)\.joints_deg"
    if place == "pose":
        data = {"closed": True, "cycle": [
            {"name": "home", "joints_deg": [85, 5, 60, -35, 90, 115], "kind": "stop"},
            {"name": "up", "pose": {"xyz": [0.3, 0.2, 0.6], "rpy_deg": values}, "kind": "stop"}]}
        return data, r"cycle\[1\] \(up\)\.pose\.rpy_deg"
    if place == "obstacle":
        data["obstacles"].append({"type": "box", "center": [0, -0.7, 0.1], "size": [0.1, 0.1, 0.1],
                                  "rpy_deg": values})
        return data, r"obstacles\[7\]\.rpy_deg"
    if place == "tool tcp":
        data["tool"]["tcp"]["rpy_deg"] = values
        return data, r"tool\.tcp\.rpy_deg"
    data["tool"]["shapes"][0]["rpy_deg"] = values
    return data, r"tool\.shapes\[0\]\.rpy_deg"


@pytest.mark.parametrize("place", ["joints_deg", "pose", "obstacle", "tool tcp", "tool shape"])
def test_every_angle_a_cycle_file_gives_in_degrees_gets_the_same_rule(place):
    """pi/2, 0, pi/4 typed under a degrees key warns wherever it stands; 2, 0, 1 degrees does not."""
    data, key = _in_cycle(place, [1.5708, 0, 0.7854])
    with pytest.warns(UserWarning, match=rf"^{key} = \[1\.5708, 0\.0, 0\.7854.*look like radians.*read as "
                                         "degrees"):
        resolve_cycle(data)
    quiet(_in_cycle(place, [2, 0, 1])[0])


def test_the_scenario_and_the_cycle_share_the_rule():
    from aubo_env.scenario.scenario import Scenario

    with pytest.warns(UserWarning, match=r"^start_deg = \[1\.4835, .*look like radians.*Give radians as "
                                         "start:"):
        Scenario.from_dict({"start_deg": HOME_RAD, "goal_deg": [90, -90, 0, 60, 70, 20]})


@pytest.mark.parametrize("values, radians", [
    (HOME_RAD, True),                            # six values with decimals, all within 2 pi
    ([0.78, -1.57, -0.26, 0.87, 1.05, 0.26], True),
    ([0, 0, 1.57, 0, 0, 0], True),               # one value, 8e-4 from pi/2
    ([3.14159, 0, 0], True),                     # pi
    ([85, 5, 60, -35, 90, 115], False),          # degrees
    ([0, 0, 0, 0, 0, 0], False),                 # all zero
    ([2.5, 0, 0], False),                        # a lone tilt of 2.5 deg: 0.12 from 5 pi / 6
    ([0.5, 0, 0], False),                        # 0.024 from pi / 6
    ([1, 2, 3, 0, 0, 0], False),                 # whole numbers are degrees
    ([3.14, 0, 90], False),                      # 90 is beyond 2 pi: degrees
    ([6.2833, 0.5, 1.5], False),                 # 6.2833 is beyond 2 pi (6.2832)
])
def test_the_rule_on_hand_picked_angles(values, radians):
    from aubo_env.files.readers import radians_like

    assert (radians_like(values) is not None) == radians


def test_degrees_under_joints_are_refused_naming_the_point_and_the_degrees_key():
    """85 rad is 4870.14 deg, far outside the +-175 deg of every joint."""
    data = example()
    data["cycle"][0]["joints"] = data["cycle"][0].pop("joints_deg")
    with pytest.raises(ValueError, match=r"^cycle\[0\] \(home\) \[85\.0, .*\] rad has joint 1 at 4870\.14 "
                                         r"deg, outside its limit \+-175\.00 deg \(degrees\? give them as "
                                         r"joints_deg\)$"):
        resolve_cycle(data)


# -- 2. limits: the arm's own bound every limit a file gives --------------------------------

#: The AUBO-i5's own limits (rad/s, rad/s^2): AUBO's URDF and ROS driver.
OWN_VELOCITY = [2.5964] * 3 + [3.1105] * 3
OWN_ACCELERATION = [8.65] * 3 + [10.37] * 3


@pytest.mark.parametrize("key, values, ratio, unit", [
    ("velocity", [150, 150, 150, 180, 180, 180], 180 / 3.1105, r"deg/s\? limits\.velocity is in rad/s"),
    ("acceleration", [500] * 6, 500 / 8.65, r"deg/s\^2\? limits\.acceleration is in rad/s\^2"),
    ("position", [175] * 6, 175 / math.radians(175), r"degrees\? limits\.position is in rad"),
])
def test_limits_in_degrees_are_refused_naming_the_unit(key, values, ratio, unit):
    data = example()
    data["limits"] = {key: values}
    with pytest.raises(ValueError, match=rf"^limits\.{key} = \[.*\] is {ratio:.3g} times the AUBO-i5's own "
                                         rf"limit.*: {unit}$"):
        resolve_cycle(data)


def test_limits_above_the_arms_own_warn_and_are_kept_and_its_own_do_not():
    data = example()
    data["limits"] = {"velocity": [3.0] * 6, "acceleration": OWN_ACCELERATION}
    with pytest.warns(UserWarning) as caught:
        cycle = resolve_cycle(data)
    said = [str(w.message) for w in caught]
    assert len(said) == 1 and re.match(r"^limits\.velocity = \[3\.0, .*\]: 3 rad/s \(joint 1\) is above the "
                                       r"AUBO-i5's own limit, 2\.5964 rad/s", said[0]), said
    np.testing.assert_array_equal(cycle.cell.limits.velocity, [3.0] * 6)
    data["limits"] = {"velocity": OWN_VELOCITY, "acceleration": OWN_ACCELERATION}
    quiet(data)


def test_the_refusal_starts_above_ten_times_the_arms_own():
    from aubo_env.files.readers import check_limit

    with pytest.warns(UserWarning, match=r"above the AUBO-i5's own limit"):
        check_limit(25.964, "limits.velocity", OWN_VELOCITY, "rad/s", "deg/s")  # 10 times: a warning
    with pytest.raises(ValueError, match=r"10 times"):
        check_limit(25.97, "limits.velocity", OWN_VELOCITY, "rad/s", "deg/s")


def test_the_same_rule_serves_a_single_limit_such_as_a_tcp_speed():
    """The TCP speed (m/s) and jerk limits to come call the same function."""
    from aubo_env.files.readers import check_limit

    with pytest.raises(ValueError, match=r"^limits\.tcp_speed = 250\.0 is 125 times the AUBO-i5's own limit, "
                                         r"2 m/s: mm/s\? limits\.tcp_speed is in m/s$"):
        check_limit(250.0, "limits.tcp_speed", 2.0, "m/s", "mm/s")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_limit(1.5, "limits.tcp_speed", 2.0, "m/s", "mm/s")


# -- 3. sizes only a unit slip explains ----------------------------------------------------


def test_a_tolerance_larger_than_its_line_warns_naming_the_unit_and_is_kept():
    data = example()
    data["cycle"][2]["tolerance"] = 2
    with pytest.warns(UserWarning, match=r"^cycle\[2\] \(pick\)\.tolerance = 2 m is larger than its approach "
                                         r"line \(0\.08 m\): millimetres\? .* is in metres$"):
        cycle = resolve_cycle(data)
    assert cycle.points[2].tolerance == 2.0
    data["cycle"][2]["tolerance"] = 0.08  # as long as the line: allowed
    quiet(data)


def test_a_dwell_over_a_minute_warns_naming_the_unit():
    data = example()
    data["cycle"][2]["dwell_s"] = 300
    with pytest.warns(UserWarning, match=r"^cycle\[2\] \(pick\)\.dwell_s = 300 s is over a minute: "
                                         r"milliseconds\? .* is in seconds$"):
        cycle = resolve_cycle(data)
    assert cycle.dwell_s == pytest.approx(300.3)  # 300 s and place's 0.3 s, as given
    data["cycle"][2]["dwell_s"] = 60
    quiet(data)


def test_an_approach_longer_than_the_arms_reach_warns_before_the_line_is_refused():
    assert ARM_REACH == pytest.approx(0.8865, abs=1e-12)  # AUBO-i5 data sheet: 886.5 mm
    data = example()
    data["cycle"][2]["approach"] = 80
    with pytest.warns(UserWarning, match=r"^cycle\[2\] \(pick\)\.approach = 80 m is longer than the arm's "
                                         r"reach \(0\.8865 m\): millimetres\?"):
        with pytest.raises(ValueError, match=r"^cycle\[2\] \(pick\)\.approach: the line leaves the "
                                             "workspace"):
            resolve_cycle(data)


def test_a_tolerance_without_a_line_warns_and_on_a_pass_point_is_refused():
    data = example()
    data["cycle"][0]["tolerance"] = 0.001
    with pytest.warns(UserWarning, match=r"^cycle\[0\] \(home\)\.tolerance = 0\.001 m is unused"):
        resolve_cycle(data)
    data = example()
    data["cycle"][1]["tolerance"] = 0.001
    with pytest.raises(ValueError, match=r"^cycle\[1\] \(above pick\): tolerance = 0\.001 belongs to a stop"):
        resolve_cycle(data)


@pytest.mark.parametrize("value", [0, -0.002, "2 mm"])
def test_a_tolerance_that_is_not_positive_gets_the_one_rule(value):
    data = example()
    data["cycle"][2]["tolerance"] = value
    with pytest.raises(ValueError, match=rf"^cycle\[2\] \(pick\)\.tolerance must be a positive number "
                                         rf"\(m\), got {re.escape(repr(value))}$"):
        resolve_cycle(data)


# -- 4 and 6. two consecutive points, or knots, at one place --------------------------------


def _refused(data: dict, first: str, second: str, advice: str) -> None:
    with pytest.raises(ValueError, match=rf"^{first} and {second} are one place \(.*\): {advice}"):
        resolve_cycle(data)


def test_the_same_stop_twice_is_refused_naming_both():
    data = example()
    data["cycle"].insert(1, {**data["cycle"][0], "name": "home again", "dwell_s": 0.5})
    _refused(data, r"cycle\[0\] \(home\)", r"cycle\[1\] \(home again\)", "a leg between them has no length")


def test_a_closed_cycle_that_ends_at_its_first_point_is_refused():
    data = example()
    data["cycle"].append({**data["cycle"][0], "name": "home again"})
    _refused(data, r"cycle\[5\] \(home again\)", r"cycle\[0\] \(home\)",
             "closed: true returns to the first point")
    data["closed"] = False  # open, the same file is a cycle out and home: the last point is a stop to plan to
    data["cycle"][4].pop("retreat")
    quiet(data)


def test_two_equal_pass_points_are_refused():
    data = example()
    data["cycle"].insert(2, {**data["cycle"][1], "name": "above pick again"})
    _refused(data, r"cycle\[1\] \(above pick\)", r"cycle\[2\] \(above pick again\)", "the path cannot pass")


def test_a_pass_point_at_the_next_stop_is_refused():
    data = example()
    data["cycle"][1]["pose"] = copy.deepcopy(data["cycle"][2]["pose"])
    _refused(data, r"cycle\[1\] \(above pick\)", r"cycle\[2\] \(pick\)",
             "a pass point at a stop is that stop")


def test_a_pass_point_at_an_approachs_start_is_refused():
    """pick is at z = 0.06 m with an 8 cm approach down the tool axis: its line starts at 0.14 m."""
    data = example()
    data["cycle"][1]["pose"]["xyz"][2] = 0.06 + 0.08
    _refused(data, r"cycle\[1\] \(above pick\)", r"the start of cycle\[2\] \(pick\)'s approach",
             "the line's start is passed without stopping already")


def test_a_pass_point_at_a_retreats_end_is_refused():
    data = example()
    data["cycle"].insert(3, {"name": "out", "pose": {"xyz": [-0.36, 0.54, 0.14], "rpy_deg": [180, 0, 30]},
                             "kind": "pass"})
    _refused(data, r"the end of cycle\[2\] \(pick\)'s retreat", r"cycle\[3\] \(out\)",
             "the line's end is passed without stopping already")


def test_a_pass_point_a_millimetre_from_a_lines_start_warns_with_the_distance():
    """1 mm above the line's start: no longer one place, but a way too short to plan."""
    data = example()
    data["cycle"][1]["pose"]["xyz"][2] = 0.14 + 0.001
    with pytest.warns(UserWarning, match=r"^cycle\[1\] \(above pick\) and the start of cycle\[2\] \(pick\)'s "
                                         r"approach are 1\.0 mm apart .*often fails to plan"):
        resolve_cycle(data)
    data["cycle"][1]["pose"]["xyz"][2] = 0.14 + 0.02  # 2 cm: planned at 6,000 episodes
    quiet(data)


def test_two_stops_a_millimetre_apart_are_a_tiny_move_and_do_not_warn():
    data = example()
    near = [85, 5, 60, -35, 90, 115.05]  # 0.05 deg = 0.00087 rad apart on joint 6: refused as one place
    data["cycle"].insert(1, {"name": "home nudged", "joints_deg": near, "kind": "stop"})
    with pytest.raises(ValueError, match=r"one place"):
        resolve_cycle(data)
    data["cycle"][1]["joints_deg"] = [85, 5, 60, -35, 90, 115.3]  # 0.3 deg = 0.0052 rad: a tiny move, planned
    quiet(data)


def test_a_pass_point_inside_the_approach_line_warns_with_the_distances():
    """The pass point 2 cm below the line's start (0.12 m): the path goes 2 cm back up."""
    data = example()
    data["cycle"][1]["pose"]["xyz"][2] = 0.12
    with pytest.warns(UserWarning, match=r"^cycle\[2\] \(pick\)\.approach: cycle\[1\] \(above pick\) lies "
                                         r"0\.020 m inside the 0\.08 m line.*an approach shorter than "
                                         r"0\.060 m avoids it$"):
        resolve_cycle(data)
    data["cycle"][1]["pose"]["xyz"][2] = 0.16  # 2 cm above it: the ordinary way in
    quiet(data)


# -- 5. defaults said aloud -----------------------------------------------------------------


def test_a_point_without_kind_is_a_stop_and_the_cycle_says_so():
    data = example()
    del data["cycle"][1]["kind"]
    cycle = resolve_cycle(data)
    assert cycle.points[1].kind == "stop" and len(cycle.legs) == 4  # above pick now ends a leg
    assert cycle.defaults() == ["cycle[1] (above pick): no kind given, so a stop (the arm rests there)"]
    assert quiet(example()).defaults() == []


def test_a_tool_without_tcp_is_said_to_be_at_the_flange():
    data = example()
    del data["tool"]["tcp"]
    data["cycle"] = [data["cycle"][0], {"joints_deg": [45, -90, -15, 50, 60, 15], "kind": "stop"}]
    data["obstacles"] = []
    cycle = resolve_cycle(data)
    np.testing.assert_array_equal(cycle.cell.tool.tcp, np.eye(4))
    assert cycle.defaults() == ["tool: no tcp given, so the TCP is the flange (poses and lines are the "
                                "flange's)"]
    assert "TCP at the flange (the tool gives no tcp" in cycle.cell.tool.describe()


def test_a_pose_the_flange_cannot_take_says_the_tool_gave_no_tcp():
    data = example()
    del data["tool"]["tcp"]
    with pytest.raises(ValueError, match=r"^cycle\[2\] \(pick\)\.pose: .*\(the tool gives no tcp, so this "
                                         r"pose is the flange's: is the TCP missing\?\)$"):
        resolve_cycle(data)


def test_events_belong_to_stops_and_come_at_their_arrival_in_order():
    """A stop's events are read as given (a lone name a list of one); a pass point's are
    refused, naming it; an open cycle's first stop has its events at t = 0 (the arm starts
    there, its dwell before the first leg), a later stop's at its arrival."""
    from helpers import three_point_cycle

    from aubo_env.cycle.episode import CycleTrajectory
    from aubo_env.motion.trajectory import CubicTrajectory

    data = three_point_cycle(closed=False)
    data["cycle"][0]["events"] = "start_conveyor"
    data["cycle"][2]["events"] = ["close_gripper", "vacuum_on"]
    cycle = quiet(data)
    assert [p.events for p in cycle.points] == [("start_conveyor",), (), ("close_gripper", "vacuum_on")]
    legs = [CubicTrajectory(leg.anchors, np.full(len(leg.anchors) - 1, 0.5)) for leg in cycle.legs]
    traj = CycleTrajectory(cycle, legs)
    assert traj.stop_events == [(0.0, 0, "start_conveyor"), (1.0, 2, "close_gripper"), (1.0, 2, "vacuum_on")]
    for bad, words in (({"kind": "pass", "events": ["close_gripper"]}, r"cycle\[1\] \(over\): events"),
                       ({"events": [3]}, r"cycle\[1\] \(over\)\.events must be a list of names"),
                       ({"events": [""]}, r"cycle\[1\] \(over\)\.events must be a list of names")):
        wrong = three_point_cycle()
        wrong["cycle"][1].update(bad)
        with pytest.raises(ValueError, match=words):
            resolve_cycle(wrong)
