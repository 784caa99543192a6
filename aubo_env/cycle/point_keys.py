"""A cycle point's sizes and events, read and checked: its dwell (s), approach and
retreat lengths and tolerance (m), and a stop's events (`aubo_env.cycle.cycle` reads
the rest of the point)."""

from __future__ import annotations

import warnings

import numpy as np

from aubo_env.cycle.legs import DEFAULT_TOLERANCE
from aubo_env.files.readers import check_size, is_number
from aubo_env.kinematics.robot import DH_A, DH_D

#: A dwell above this (s) warns: milliseconds typed as seconds, most likely.
MOST_DWELL_S = 60.0
#: The AUBO-i5's reach (m): its stated working radius, 886.5 mm, the shoulder-to-wrist
#: length a2 + a3 + d5.  An approach or retreat longer than this warns (millimetres?).
ARM_REACH = float(DH_A[2] + DH_A[3] + DH_D[4])


def _amount(value, key: str, unit: str, positive: bool = False) -> float:
    """A length or duration of a point: a finite number, at least 0 (above 0 when
    ``positive``); ValueError naming ``key``, the rule and the value."""
    least_ok = (lambda v: v > 0) if positive else (lambda v: v >= 0)
    if not (is_number(value) and np.isfinite(float(value)) and least_ok(float(value))):
        rule = "a positive" if positive else "a non-negative"
        raise ValueError(f"{key} must be {rule} number ({unit}), got {value!r}")
    return float(value)


def point_sizes(raw: dict, label: str, kind: str) -> dict:
    """A point's dwell (s), approach, retreat and tolerance (m), checked: the rules, and a
    warning naming the unit for a size that only a unit slip explains (a dwell over a
    minute, a line longer than the arm's reach, a tolerance larger than its line)."""
    out = {key: _amount(raw.get(key, 0.0), f"{label}.{key}", unit)
           for key, unit in (("dwell_s", "s"), ("approach", "m"), ("retreat", "m"))}
    out["tolerance"] = _amount(raw.get("tolerance", DEFAULT_TOLERANCE), f"{label}.tolerance", "m", True)
    if kind == "pass":
        for key in ("dwell_s", "approach", "retreat", "tolerance"):
            if key in raw and (key == "tolerance" or out[key] > 0):
                raise ValueError(f"{label}: {key} = {raw[key]!r} belongs to a stop; a pass point is passed "
                                 "without stopping")
    check_size(out["dwell_s"], f"{label}.dwell_s", MOST_DWELL_S, "s", "milliseconds", "over a minute")
    for key in ("approach", "retreat"):
        check_size(out[key], f"{label}.{key}", ARM_REACH, "m", "millimetres",
                   f"longer than the arm's reach ({ARM_REACH:g} m)")
    lines = [key for key in ("approach", "retreat") if out[key] > 0]
    if "tolerance" in raw and not lines:
        warnings.warn(f"{label}.tolerance = {raw['tolerance']!r} m is unused: the point has no approach or "
                      "retreat line", UserWarning, stacklevel=4)
    if lines:
        shortest = min(lines, key=lambda k: out[k])
        check_size(out["tolerance"], f"{label}.tolerance", out[shortest], "m", "millimetres",
                   f"larger than its {shortest} line ({out[shortest]:g} m)")
    return out


def point_events(raw: dict, label: str, kind: str) -> tuple[str, ...]:
    """A stop's ``events`` (names, in order: what the cell does there, e.g. close_gripper),
    checked; a pass point's are refused (the arm does not rest there for them)."""
    if "events" not in raw:
        return ()
    events = raw["events"]
    if isinstance(events, str):
        events = [events]
    if not isinstance(events, list) or not all(isinstance(e, str) and e.strip() for e in events):
        raise ValueError(f"{label}.events must be a list of names such as [close_gripper], got "
                         f"{raw['events']!r}")
    if kind == "pass":
        raise ValueError(f"{label}: events = {raw['events']!r} belong to a stop: a pass point is passed "
                         "without stopping, so nothing can be done there; make it a stop with a dwell_s "
                         "for them")
    return tuple(e.strip() for e in events)
