"""Whole cycles: a file of stops, pass points, straight approach and retreat lines and
dwells ([`Cycle`][aubo_env.cycle.cycle.Cycle]), fly-by zones ([`Zone`][aubo_env.cycle.zones.Zone]), cut into
legs from stop to stop, and scored as one episode.

    >>> from aubo_env.cycle import as_cycle
    >>> cycle = as_cycle("examples/cycle.yaml")
    >>> len(cycle.legs) > 0
    True
"""

from aubo_env.cycle.cycle import CYCLE_KEYS, KINDS, POINT_KEYS, Cycle, as_cycle, is_cycle, paper_cycle
from aubo_env.cycle.episode import CycleConfig, CycleEpisode, CycleTrajectory
from aubo_env.cycle.legs import CyclePoint, Leg, Line
from aubo_env.cycle.passages import sampled_line_deviations, sampled_zone_passages
from aubo_env.cycle.zones import Zone

__all__ = ["CYCLE_KEYS", "KINDS", "POINT_KEYS", "Cycle", "CycleConfig", "CycleEpisode", "CyclePoint",
           "CycleTrajectory", "Leg", "Line", "Zone", "as_cycle", "is_cycle", "paper_cycle",
           "sampled_line_deviations", "sampled_zone_passages"]
