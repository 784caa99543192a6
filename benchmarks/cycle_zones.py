"""Fly-by zones: what passing near the example cycle's "above" points saves.

    python benchmarks/run.py --only zones

``examples/cycle.yaml`` planned at its defaults (seed 0), its two pass points ("above
pick", "above place") passed exactly, then within 2 cm and 5 cm (``zone``, the default
``zone_deg`` of 5 degrees), and within 5 cm at 15 degrees: the cycle time, its gain over
the exact passes, each zone's passage as planned (the TCP's distance and turn at the
knot's instant) and its closest 1 ms sample, and the CPU seconds of the plan
(``time.process_time`` after a warm-up plan, same process).
"""

from __future__ import annotations

import copy
import sys
import time
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import markdown_table  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CYCLE = ROOT / "examples" / "cycle.yaml"
#: (zone m, zone_deg) on both "above" points; None: passed exactly.
VARIANTS = (None, (0.02, 5.0), (0.05, 5.0), (0.05, 15.0))


def zoned(data: dict, zone: tuple | None) -> dict:
    """The cycle with ``zone`` (m, degrees) on each pass point."""
    data = copy.deepcopy(data)
    for point in data["cycle"]:
        if point.get("kind") == "pass" and zone is not None:
            point["zone"], point["zone_deg"] = zone
    return data


def run(quick: bool = False) -> str:
    from aubo_env.cycle.zones import ZONE_SLACK
    from optimizers.planning.cycle_planner import plan_cycle

    data = yaml.safe_load(CYCLE.read_text())
    budget = 1_200 if quick else None
    plan_cycle(zoned(data, VARIANTS[1]), budget=600, seed=99, progress=False)  # warm-up: imports, caches
    rows, exact = [], None
    for zone in VARIANTS[:2] if quick else VARIANTS:
        cpu = time.process_time()
        plan = plan_cycle(zoned(data, zone), budget=budget, seed=0, progress=False)
        cpu = time.process_time() - cpu
        exact = plan.cycle_time if zone is None else exact
        passages = "; ".join(
            f"{plan.cycle.points[z['point']].name}: {z['distance_m'] * 1e3:.1f} mm, {z['turn_deg']:.2f} deg "
            f"(1 ms: {z['sampled_distance_m'] * 1e3:.1f} mm)" for z in plan.zones) or "exact"
        rows.append(["exact" if zone is None else f"{zone[0] * 100:g} cm, {zone[1]:g} deg",
                     f"{plan.cycle_time:.4f}", " + ".join(f"{t:.3f}" for t in plan.trajectory.leg_durations),
                     f"{100 * (1 - plan.cycle_time / exact):.1f}%", passages,
                     "yes" if all(z["within"] for z in plan.zones) else "no", f"{cpu:.1f}", plan.evaluations])
    table = markdown_table(["zones on the 'above' points", "cycle (s)", "its legs (s)", "gain", "passage: "
                            "distance and turn at the knot (closest 1 ms sample)", "within at 1 ms",
                            "CPU (s)", "episodes"], rows)
    return (f"Cycle `examples/cycle.yaml` at its default budget, seed 0; each zone on both pass points.\n\n"
            f"{table}\n\nThe passage is certified at the knot's instant (the plan uses at most "
            f"{ZONE_SLACK:g} of the zone there, the episode's `ZONE_SLACK`) and re-checked every 1 ms "
            "between the fixed knots around it; the closest sample need not be the knot's instant. A "
            "zoned leg is polished twice (its knot held, then free).")
