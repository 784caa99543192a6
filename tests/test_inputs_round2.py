"""What a new user trips over, round 2 (issue 21): the file reader (duplicate keys, YAML
numbers in exponent form, files without a suffix), orientations in the wrong unit or not
of unit length, the command line's messages and help, and guarantees that had no test."""

import json

import numpy as np
import pytest

from aubo_env.files import read_mapping
from aubo_env.scenario import Scenario

PAPER_ENDS = "start_deg: [45, -90, -15, 50, 60, 15]\ngoal_deg: [90, -90, 0, 60, 70, 20]\n"
SPHERE = "  - {center: [0.3, 0.7, 0.2], radius: 0.1}\n"


# -- the file reader: duplicate keys ---------------------------------------------------------
def test_a_yaml_key_given_twice_is_refused_at_any_depth_naming_key_file_and_line(tmp_path):
    top = tmp_path / "top.yaml"
    top.write_text(PAPER_ENDS + "obstacles:\n" + SPHERE + "obstacles: []\n")
    with pytest.raises(ValueError) as error:
        Scenario.load(top)
    message = str(error.value)
    assert str(top) in message and "duplicate key 'obstacles'" in message
    assert "line 5" in message and "first given at line 3" in message  # the two obstacles: lines
    deep = tmp_path / "deep.yaml"
    deep.write_text(PAPER_ENDS + "obstacles:\n  - center: [0.3, 0.7, 0.2]\n    radius: 0.1\n    radius: 0.2\n")
    with pytest.raises(ValueError, match=r"line 6, .*duplicate key 'radius' \(first given at line 5"):
        Scenario.load(deep)


def test_a_json_key_given_twice_is_refused_at_any_depth(tmp_path):
    ends = {"start_deg": [45, -90, -15, 50, 60, 15], "goal_deg": [90, -90, 0, 60, 70, 20]}
    body = json.dumps(ends)[:-1]
    top = tmp_path / "top.json"
    # The case of the issue: the second, empty list would have planned "no obstacles".
    top.write_text(body + ', "obstacles": [{"center": [0.3, 0.7, 0.2], "radius": 0.1}], "obstacles": []}')
    with pytest.raises(ValueError) as error:
        Scenario.load(top)
    assert str(top) in str(error.value) and "duplicate key 'obstacles'" in str(error.value)
    deep = tmp_path / "deep.json"
    deep.write_text(body + ', "limits": {"velocity": [1, 1, 1, 1, 1, 1], "velocity": [2, 2, 2, 2, 2, 2]}}')
    with pytest.raises(ValueError, match="duplicate key 'velocity'"):
        Scenario.load(deep)


def test_a_yaml_merge_key_still_overrides(tmp_path):
    """``<<`` merges a mapping whose keys the mapping may override: that is no duplicate."""
    path = tmp_path / "merge.yaml"
    path.write_text("base: &b {x: 1, y: 2}\nother:\n  <<: *b\n  x: 5\n")
    assert read_mapping(path)["other"] == {"x": 5, "y": 2}


# -- the file reader: YAML numbers in exponent form --------------------------------------------
@pytest.mark.parametrize("text, value", [
    ("1e-1", 0.1), ("1E5", 1e5), ("-2e+3", -2000.0), (".5e1", 5.0), ("5e-2", 0.05), ("+3e0", 3.0),
    ("1.5e-3", 1.5e-3), ("2.E1", 20.0),
])
def test_yaml_numbers_in_exponent_form_are_numbers(tmp_path, text, value):
    path = tmp_path / "n.yaml"
    path.write_text(f"x: {text}\nwords: [1e, e5, 12e, 1e-1x]\n")
    data = read_mapping(path)
    assert isinstance(data["x"], float) and data["x"] == value
    assert data["words"] == ["1e", "e5", "12e", "1e-1x"]  # not numbers: still strings


def test_a_scenario_reads_exponent_numbers_as_numbers(tmp_path):
    path = tmp_path / "task.yaml"
    path.write_text(PAPER_ENDS + "obstacles:\n  - {center: [3e-1, 7e-1, 2e-1], radius: 1e-1}\n"
                    "link_radius: 5e-2\n")
    scenario = Scenario.load(path)
    assert scenario.link_radius == 0.05
    assert scenario.obstacles[0].center == (0.3, 0.7, 0.2) and scenario.obstacles[0].radius == 0.1


def test_the_yaml_rule_does_not_change_pyyaml_for_everyone_else():
    import yaml

    assert yaml.safe_load("x: 1e-1") == {"x": "1e-1"}


# -- the file reader: a file without a known suffix -----------------------------------------
def test_a_file_without_a_suffix_is_json_when_it_is_json_and_yaml_otherwise(tmp_path):
    yaml_file = tmp_path / "task"
    yaml_file.write_text(PAPER_ENDS + "obstacles:\n" + SPHERE)
    json_file = tmp_path / "task.txt"
    json_file.write_text(json.dumps({"start_deg": [45, -90, -15, 50, 60, 15],
                                     "goal_deg": [90, -90, 0, 60, 70, 20],
                                     "obstacles": [{"center": [0.3, 0.7, 0.2], "radius": 0.1}]}))
    a, b = Scenario.load(yaml_file), Scenario.load(json_file)
    np.testing.assert_array_equal(a.start, np.deg2rad([45, -90, -15, 50, 60, 15]))
    assert a.obstacles == b.obstacles and np.array_equal(a.goal, b.goal)
    broken = tmp_path / "broken"
    broken.write_text("start_deg: [45, -90\n")
    with pytest.raises(ValueError, match=r"broken: not valid YAML at line 2"):
        Scenario.load(broken)
    twice = tmp_path / "twice"
    twice.write_text('{"a": 1, "a": 2}')
    with pytest.raises(ValueError, match="duplicate key 'a'"):
        read_mapping(twice)


def test_a_json_suffix_is_read_as_json_only(tmp_path):
    path = tmp_path / "task.json"
    path.write_text(PAPER_ENDS)
    with pytest.raises(ValueError, match="not valid JSON at line 1"):
        Scenario.load(path)
