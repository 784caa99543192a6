"""A planned cycle's summary and files: result.json, trajectory.csv (250 Hz, the whole
cycle, with a ``point`` column), its sidecar trajectory.json, and the plots.

The CSV's columns are the single motion's ([`CSV_COLUMNS`][optimizers.report.outputs.CSV_COLUMNS])
then ``point``: the index of the last cycle point passed or reached (0 from the start).
Every file is written atomically; plots and the 3D view (view.html) a previous run left are
removed with ``plots=False``.

A cycle longer than `CSV_MAX_SECONDS` is refused before anything is written
(`csv_refusal`, which the command line also asks before planning); the CSV is
sampled and written `CSV_CHUNK_ROWS` rows at a time, so a long dwell is never held
in memory.  result.json is written after the CSV, its sidecar and the plots, the previous
one removed first: a folder whose writing stopped half-way has no result.json, and a write
that fails removes the plan files it left (the command line then writes a result.json
saying the run failed).  view.html, read from result.json and the CSV, comes last; a view
its module refuses (a cycle of minutes passes its 5 MB) is left out with a warning: the
plan stands.
"""

from __future__ import annotations

import json
import os
import warnings
from pathlib import Path

import numpy as np

from aubo_env import __version__
from aubo_env.cycle.cycle import Cycle
from aubo_env.files.atomic import atomic_write_text
from aubo_env.files.provenance import provenance
from optimizers.planning.cycle_planner import CyclePlan
from optimizers.report.outputs import CSV_COLUMNS, CSV_RATE_HZ, DATA_FILES, VIEW_FILES, _remove, motion_record
from optimizers.report.summary import motion_lines

CYCLE_CSV_COLUMNS = (*CSV_COLUMNS, "point")
#: The CSV's last column when the cycle's stops have events: the events (names joined by
#: ";") in the first row at or after their time, empty in every other row.
EVENT_COLUMN = "event"
CYCLE_PLOT_FILES = ("path3d.png", "joints.png", "convergence.png")
#: The longest cycle (s) trajectory.csv holds: an hour, 900,001 rows at 250 Hz (about 230 MB).
CSV_MAX_SECONDS = 3600.0
#: Rows of trajectory.csv sampled and formatted at a time (about 6 MB of text).
CSV_CHUNK_ROWS = 25_000


def csv_refusal(cycle: Cycle, seconds: float, at_least: bool = False) -> str | None:
    """Why trajectory.csv cannot hold a cycle of ``seconds`` s (``at_least``: a lower bound),
    naming its longest dwell; None when it can."""
    if seconds <= CSV_MAX_SECONDS:
        return None
    longest = max(cycle.points, key=lambda p: p.dwell_s)
    lasts = f"lasts {'at least ' if at_least else ''}{seconds:g} s"
    rows = int(CSV_MAX_SECONDS * CSV_RATE_HZ) + 1
    return (f"the cycle {lasts} (its dwells {cycle.dwell_s:g} s): trajectory.csv at {CSV_RATE_HZ:g} Hz "
            f"holds at most {CSV_MAX_SECONDS:g} s ({rows:,} rows); shorten the dwells "
            f"({longest.label}.dwell_s is {longest.dwell_s:g} s)")


def _point_name(plan: CyclePlan, index: int) -> str:
    point = plan.cycle.points[index]
    return point.name or f"cycle[{index}]"


def leg_records(plan: CyclePlan) -> list[dict]:
    """One record per leg: its stops, duration, bound, clearances and lines."""
    out = []
    for leg, traj, bound, relaxed, exact in zip(plan.cycle.legs, plan.trajectory.legs, plan.leg_bounds,
                                                plan.relaxed_bounds, plan.exact_clearances, strict=True):
        points = [plan.cycle.points[i] for _, i in sorted(leg.points.items())]
        out.append({
            "leg": leg.index + 1,
            "from": _point_name(plan, points[0].index), "to": _point_name(plan, points[-1].index),
            "passes": [_point_name(plan, p.index) for p in points[1:-1]],
            "duration_s": traj.duration,
            "bang_bang_bound_s": bound,
            "relaxed_bound_s": relaxed,
            "exact_clearance_m": {"obstacle": float(exact[0]) if plan.scenario.obstacles else None,
                                  "floor": float(exact[1]), "self": float(exact[2])},
            "lines": [{k: v for k, v in line.items() if k != "leg"} for line in plan.lines
                      if line["leg"] == leg.index],
            "knots_rad": traj.knots.tolist(),
            "segment_durations_s": traj.durations.tolist(),
        })
    return out


def zone_words(zone: dict, name: str) -> str:
    """A zone's passage (a record of
    [`sampled_zone_passages`][aubo_env.cycle.passages.sampled_zone_passages]) in a line of the summary."""
    if zone["kind"] == "pose":
        return (f"  zone of {name}: passed {zone['distance_m'] * 1e3:.1f} mm from it, turned "
                f"{zone['turn_deg']:.2f} deg, at t = {zone['t_s']:.4f} s (zone {zone['zone_m'] * 1e3:g} mm, "
                f"{zone['zone_deg']:g} deg); the closest 1 ms sample "
                f"{zone['sampled_distance_m'] * 1e3:.1f} mm")
    return (f"  zone of {name}: passed within {zone['deviation_deg']:.2f} deg on every joint, at t = "
            f"{zone['t_s']:.4f} s (zone {zone['zone_joints_deg']:g} deg); the closest 1 ms sample "
            f"{zone['sampled_deviation_deg']:.2f} deg")


def cycle_summary(plan: CyclePlan) -> str:
    """A few lines a person reads: the cycle time, the tool, each default the file left to
    the reader ([`defaults`][aubo_env.cycle.cycle.Cycle.defaults]) and a line per leg."""
    traj = plan.trajectory
    lines = [f"cycle {plan.cycle.name!r}: {traj.duration:.4f} s a cycle ({len(plan.cycle.legs)} legs, "
             f"{plan.cycle.dwell_s:.3f} s of dwell), {plan.evaluations} evaluations, "
             f"{plan.settings['optimizer']}",
             f"  {traj.duration / plan.relaxed_bound_s:.3f}x its relaxed bound {plan.relaxed_bound_s:.4f} s "
             "(the joints through the legs' fixed knots, each stopping where it turns back, all at "
             f"a knot at one instant, plus the dwells; the stops alone give {plan.bound_s:.4f} s)"]
    if "stopped" in plan.settings:
        lines.append(f"  {plan.settings['stopped']}")
    tool = plan.scenario.tool
    lines.append(f"  tool {tool.describe() if tool is not None else 'none (the bare flange)'}")
    lines += ["  " + text for text in motion_lines(plan.motion_check, plan.scenario.limits, tool)]
    lines += [f"  default: {said}" for said in plan.cycle.defaults()]
    if plan.ik:
        probes = plan.ik["probes"]
        tried = [r for r in probes if r.get("probe_s") is not None]
        branches = [p.branch for p in plan.cycle.points]
        lines.append(f"  branches {branches}: the fastest of {len(tried)} probes of {plan.ik['probe_budget']}"
                     f" episodes over {len(probes)} assignments, least total bound "
                     f"first ({plan.ik['probe_episodes']} episodes in all" +
                     ("; the plan is the winning probe's" if plan.source == "branch probe" else "") + ")")
    for record in leg_records(plan):
        via = f" via {', '.join(record['passes'])}" if record["passes"] else ""
        clear = record["exact_clearance_m"]
        obstacle = ("no obstacle" if clear["obstacle"] is None
                    else f"obstacles {clear['obstacle'] * 1e3:.1f} mm")
        text = (f"  leg {record['leg']}: {record['from']} -> {record['to']}{via}: "
                f"{record['duration_s']:.4f} s "
                f"(relaxed bound {record['relaxed_bound_s']:.4f} s); PyBullet at 1 ms: {obstacle}, floor "
                f"{clear['floor'] * 1e3:.1f} mm, self {clear['self'] * 1e3:.1f} mm")
        for line in record["lines"]:
            text += (f"; {line['kind']} of {_point_name(plan, line['point'])} within "
                     f"{line['deviation_m'] * 1e3:.2f} of {line['tolerance_m'] * 1e3:.1f} mm")
        lines.append(text)
    lines += [zone_words(zone, _point_name(plan, zone["point"])) for zone in plan.zones]
    for event in event_records(plan):
        lines.append(f"  event {event['event']!r} at {event['name']}, t = {event['t_s']:.4f} s, given its "
                     f"{event['dwell_s']:g} s dwell")
    return "\n".join(lines)


def event_records(plan: CyclePlan) -> list[dict]:
    """Each stop event with its time (s): on arrival, given the stop's dwell."""
    return [{"t_s": t, "point": i, "name": _point_name(plan, i), "event": name,
             "dwell_s": plan.cycle.points[i].dwell_s} for t, i, name in plan.trajectory.stop_events]


def event_rows(times: np.ndarray, stop_events: list, after: float = -np.inf) -> list[str]:
    """The ``event`` column at the CSV's ``times`` (s, a chunk of rows after one at ``after``
    s): each event in the first row at or after its time, names joined by ";"."""
    out = [""] * len(times)
    for t, _, name in stop_events:
        k = int(np.searchsorted(times, t - 1e-12, side="left"))
        if k < len(times) and t - 1e-12 > after:  # an earlier chunk's row holds it
            out[k] = f"{out[k]};{name}" if out[k] else name
    return out


def _csv_chunks(duration: float):
    """The CSV's sample times (s) in chunks: 0, 1/250, 2/250, ... before ``duration``, then
    ``duration`` itself (the single motion's rows, `_csv_times`)."""
    step = 1.0 / CSV_RATE_HZ
    count = int(np.ceil(duration / step))  # numpy's own length of arange(0, duration, step)
    for first in range(0, count, CSV_CHUNK_ROWS):
        t = np.arange(first, min(first + CSV_CHUNK_ROWS, count)) * step  # arange's values, i * step
        yield t[t < duration - 1e-9]
    yield np.array([duration])


def _write_csv(path: Path, traj) -> int:
    """trajectory.csv, atomically, a chunk at a time; returns its rows."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    rows = 0
    stop_events = traj.stop_events
    try:
        with open(tmp, "w") as fh:
            fh.write(",".join(CYCLE_CSV_COLUMNS + ((EVENT_COLUMN,) if stop_events else ())) + "\n")
            after = -np.inf
            for t in _csv_chunks(traj.duration):
                q, qd, qdd = traj.sample(t)
                point = traj.point_index(t)
                tail = [f",{e}" for e in event_rows(t, stop_events, after)] if stop_events else [""] * len(t)
                after = float(t[-1])
                fh.write("".join(",".join(f"{v:.9g}" for v in row) + f",{p}{e}\n"
                                 for row, p, e in zip(np.column_stack([t, q, qd, qdd]), point, tail,
                                                      strict=True)))
                rows += len(t)
            fh.flush()
            os.fsync(fh.fileno())
        tmp.replace(path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return rows


def write_cycle_outputs(plan: CyclePlan, out: str | Path, plots: bool = True) -> list[Path]:
    """Write trajectory.csv, trajectory.json, the plots and result.json into ``out``;
    ``ValueError`` before anything is written when the CSV cannot hold the cycle."""
    traj = plan.trajectory
    refusal = csv_refusal(plan.cycle, traj.duration)
    if refusal:
        raise ValueError(refusal)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "result.json", out / "trajectory.csv", out / "trajectory.json"]
    paths[0].unlink(missing_ok=True)  # the previous run's verdict goes first, this run's comes last
    try:
        _write_files(plan, out, paths, plots)
        if plots:
            paths += [out / name for name in CYCLE_PLOT_FILES]
            view = _write_view(out)
            paths += [view] if view is not None else []
    except BaseException:  # no plan file of a half-written run is left
        _remove(out, DATA_FILES + CYCLE_PLOT_FILES + VIEW_FILES)
        raise
    return paths


def _write_view(out: Path) -> Path | None:
    """view.html of the files just written, or None (and a warning) when its module refuses it."""
    from optimizers.report.view import write_view

    try:
        return write_view(out)
    except ValueError as error:
        _remove(out, VIEW_FILES)  # a previous run's view would show another cycle
        warnings.warn(f"view.html not written: {error}", stacklevel=2)
        return None


def _write_files(plan: CyclePlan, out: Path, paths: list[Path], plots: bool) -> None:
    traj = plan.trajectory
    rows = _write_csv(paths[1], traj)
    sidecar = {"file": "trajectory.csv",
               "trajectory": "a cycle: clamped cubic splines (legs), rest at each stop for its dwell",
               "columns": list(CYCLE_CSV_COLUMNS) + ([EVENT_COLUMN] if traj.stop_events else []),
               "units": {"t": "s", "q": "rad", "qd": "rad/s", "qdd": "rad/s^2", "point": "index into cycle"},
               "rate_hz": CSV_RATE_HZ, "rows": rows, "duration_s": traj.duration,
               "point": "the index of the last cycle point passed or reached (a closed cycle ends at 0 "
                        "again)",
               "stops": "the arm is at rest (qd = 0) at each stop and through its dwell, and, with the "
                        "cell's jerk limit, at zero acceleration too (qdd = 0: smooth stops, the jerk within "
                        "its limit at every instant)" if plan.scenario.limits.smooth_stops else
                        "the arm is at rest (qd = 0) at each stop and through its dwell; qdd there is each "
                        "leg's own one-sided value, not 0: a clamped cubic starts and ends with nonzero "
                        "acceleration, so the commanded acceleration jumps at every stop (unbounded jerk)",
               **({"event": "the stop events whose time falls at or before this row and after the row "
                           "before (names joined by ';'; empty in every other row): on arrival at the stop, "
                           "given its dwell (result.json events gives the exact times)"}
                  if traj.stop_events else {}),
               "closed": plan.cycle.closed, "limits": plan.scenario.limits.to_dict(),
               "collision_envelope": plan.scenario.collision.envelope.describe()}
    atomic_write_text(paths[2], json.dumps(sidecar, indent=2) + "\n")
    if plots:
        from optimizers.report import cycle_plots as cycle_report
        from optimizers.report import plots as report

        cycle_report.plot_cycle_path(plan, out / CYCLE_PLOT_FILES[0])
        report.plot_joints(plan, out / CYCLE_PLOT_FILES[1])
        cycle_report.plot_cycle_convergence(plan, out / CYCLE_PLOT_FILES[2], plan.settings.get("leg_starts"))
    else:
        _remove(out, CYCLE_PLOT_FILES + VIEW_FILES)
    record = {
        **plan.settings,
        "cycle": plan.cycle.to_dict(),
        "closed": plan.cycle.closed,
        "collision_envelope": plan.scenario.collision.envelope.describe(),
        "evaluations": plan.evaluations,
        "source": plan.source,
        "ik_branches": plan.ik,
        "timing_s": {"stages": "[wall, cpu] seconds per stage of the plan", **plan.timing},
        "feasible": True,
        "cycle_time_s": traj.duration,
        "lower_bound_s": plan.bound_s,
        "relaxed_bound_s": plan.relaxed_bound_s,
        "bound_ratio": traj.duration / plan.relaxed_bound_s,
        "dwell_s": plan.cycle.dwell_s,
        "events": event_records(plan),
        "zones": [{**zone, "name": _point_name(plan, zone["point"])} for zone in plan.zones],
        **motion_record(plan.motion_check),
        "point_times_s": [{"point": i, "name": _point_name(plan, i), "kind": plan.cycle.points[i].kind,
                           "t_s": t} for t, i in traj.events],
        "legs": leg_records(plan),
        "points": [{"point": p.index, "name": p.name, "kind": p.kind, "joints_rad": p.q.tolist(),
                    "branch": p.branch, "dwell_s": p.dwell_s, "approach_m": p.approach,
                    "retreat_m": p.retreat, "zone_m": p.zone, "zone_deg": p.zone_deg if p.zone else None,
                    "zone_joints_deg": p.zone_joints_deg}
                   for p in plan.cycle.points],
        "action": plan.action.astype(float).tolist(),
        "history": [[int(e), float(f)] for e, f in plan.result.history],
        "provenance": provenance(plan.cycle.to_dict(), __version__),
    }
    atomic_write_text(paths[0], json.dumps(record, indent=2) + "\n")
