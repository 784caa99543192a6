"""The polish of a cycle's legs: `polish_map` on one leg at a time.

A leg (`aubo_env.cycle.episode`) is a clamped spline through its fixed knots (stops,
pass points, the knots on its approach and retreat lines) and the via points of its free
sections, ``via = base + modes_range * sine_basis @ a`` with ``a`` the action's sine-mode
values; its segments keep the shares of the motion time its timing values give, and the
whole leg runs at the least time within the limits.  So, the timing values held, the
leg's path in normalised time is affine in ``a``: the single motion's polish applies with
the free rows ``a`` (box [-1, 1]) instead of the via points, and with each approach and
retreat line as a constraint (the TCP within ``line_slack * tolerance`` of it, less
`LINE_ROOM`, at `LINE_FRACTIONS` of each of its segments: the episode's own
instants and more).  A fly-by zone's knot is free too, within its box, its passage held
by the zone's own smooth measures at the knot's instant (`Zone.measures`, within
`ZONE_SLACK` of the zone, less `LINE_ROOM`).  The candidate is a leg block like any
other, scored by the episode.  A failed solve's clean best starts the next solve
(``resume`` of `polish_map`): with it (and the stages' stall at 4 batches) the cycle suite
planned the example cycle 5.3712 s for 5.3836, its shelf cycle 5.3347 for 5.4121, the work
cell's two picks 9.3284 for 9.3418, the others the same (2026-12-24).
"""

from __future__ import annotations

import numpy as np

from aubo_env.cycle.zones import ZONE_SLACK
from optimizers.planning.polish import DELTA, PolishStats, polish_map
from optimizers.planning.spline_rows import KnotMap, LineRows, TimingMap

#: Where in each line segment (fractions of its time) the TCP is held to its line: the
#: episode's own four instants, (i + 0.5) / 4, and the eighths (9 instants in all).
LINE_FRACTIONS = np.unique(np.concatenate([(np.arange(4) + 0.5) / 4, np.arange(9) / 8]))
#: Share of the line's room kept free at those instants (the 1 ms re-check sees between them).
LINE_ROOM = 0.05
#: Share of a zone's room a polished knot may miss it by and still go to the episode's
#: check (which holds it within `ZONE_SLACK`, more than this room): SLSQP's own slack.
ZONE_GIVE = 1e-4


class LegPolisher:
    """Polishes leg blocks of a [`CycleEpisode`][aubo_env.cycle.episode.CycleEpisode] on its own
    cell, margins (the episode's check: obstacle and floor ``margin``, own pairs
    ``self_margin``; m) and lines."""

    def __init__(self, episode, timed: bool = True, resume: bool = True) -> None:
        self.episode = episode
        #: Whether a failed solve's clean best starts the next solve (``resume`` of
        #: `polish_map`; the module docstring gives the gain).
        self.resume = bool(resume)
        #: Whether the polish searches the leg's timing values too (each section's share of
        #: its time), beside its via points.
        self.timed = bool(timed)
        check = episode.config.check
        self.margins = np.array([check.margin, check.margin, check.self_margin], dtype=float)

    def polishable(self, leg: int) -> bool:
        """Whether leg ``leg`` has via points to move (a leg of lines only has none)."""
        return self.episode.layouts[leg].modes_size > 0

    def candidate(self, leg: int, block: np.ndarray, delta: float = DELTA
                  ) -> tuple[np.ndarray | None, PolishStats]:
        """Leg ``leg``'s block (size,) polished with ``delta`` m kept above the margins at the
        samples, its timing values searched too (`timed`; else held): the new block,
        or None, and the work.

        A leg with fly-by zones is polished twice: its zoned knots held first, then free
        from there (SLSQP from the base with the knots free can settle in a slower local
        optimum than with them held); the faster of the two by the episode."""
        layout = self.episode.layouts[leg]
        if not layout.zone_anchors:
            return self._candidate(leg, block, delta, free_zones=False)
        held, stats = self._candidate(leg, block, delta, free_zones=False)
        free, more = self._candidate(leg, block if held is None else held, delta, free_zones=True)
        stats = _added(stats, more)
        found = [b for b in (held, free) if b is not None]
        if not found:
            return None, stats
        cost = self.episode.evaluate_leg(leg, np.array(found))["cost"]
        return found[int(np.argmin(cost))], stats

    def _candidate(self, leg: int, block: np.ndarray, delta: float, free_zones: bool
                   ) -> tuple[np.ndarray | None, PolishStats]:
        episode = self.episode
        layout, cfg, cell = episode.layouts[leg], episode.config, episode.cycle.cell
        block = np.asarray(block, dtype=float)
        knots, durations = layout.decode(block[None], cfg, cell.limits)
        knot_map, z0, scales = self._map(layout, knots[0], block, cfg.modes_range, free_zones)
        fractions = durations[0] / durations[0].sum()
        lines = []
        for line in layout.leg.lines:
            first, last = line.first_knot, line.first_knot + line.segments
            segs = np.arange(layout.anchor_knot[first], layout.anchor_knot[last])
            room = cfg.line_slack * line.tolerance * (1.0 - LINE_ROOM)
            lines.append(LineRows(np.repeat(segs, len(LINE_FRACTIONS)), np.tile(LINE_FRACTIONS, len(segs)),
                                  line.begin, line.end, room, episode.tcp))
        for anchor in layout.zone_anchors if free_zones else ():  # at the zoned knot's own instant
            zone = layout.leg.zones[anchor]
            for room, measure in zone.measures(ZONE_SLACK * (1.0 - LINE_ROOM)):
                lines.append(LineRows(np.array([layout.anchor_knot[anchor]]), np.zeros(1), None, None, room,
                                      episode.tcp, measure, give=ZONE_GIVE * room))
        inside = scales * (1.0 - 1e-9)  # just inside the box: the action's clip leaves it
        # A TCP speed limit's rows hold one set of segment shares: its polish holds the timing.
        timed = self.timed and layout.timing_end > layout.modes_size and cell.limits.tcp_speed is None
        timing = None
        if timed:
            w0 = block[layout.modes_size:layout.timing_end]
            timing = TimingMap(layout.base_durations, layout.segment_section, cfg.timing_ratio, w0,
                               -np.ones_like(w0) * (1.0 - 1e-9), np.ones_like(w0) * (1.0 - 1e-9))
        rows = layout.modes_size // 6

        def as_block(z: np.ndarray, w: np.ndarray | None = None) -> np.ndarray:
            out = block.copy()
            out[:layout.modes_size] = z[:rows].ravel()
            if free_zones:
                out[layout.timing_end:] = (z[rows:] / scales[rows:]).ravel()
            if w is not None:
                out[layout.modes_size:layout.timing_end] = w
            return out

        def certify(z: np.ndarray, w: np.ndarray | None = None) -> bool:  # the episode's own verdict
            return bool(episode.evaluate_leg(leg, as_block(z, w)[None])["feasible"][0])

        # Held timing (a TCP limit) keeps the single motion's restart: resumed, the example
        # cycle at 0.5 m/s planned 17.9315 s for 17.5984 (2026-12-24).
        same = {"delta": delta, "resume": self.resume and timed, "fractions": fractions,
                "lines": tuple(lines), "certify": certify, "stop_shares": layout.stop_shares}
        found, stats = polish_map(cell, knot_map, z0, (-inside, inside), self.margins, timing=timing, **same)
        if found is None and timed:
            # From a start far off its lines SLSQP can stall with the timing free (the test
            # cycle's base with 0.2 rad modes): the via points alone, the timing held.
            again, more = polish_map(cell, knot_map, z0, (-inside, inside), self.margins, **same)
            return (None if again is None else as_block(again)), _added(stats, more)
        if found is None:
            return None, stats
        return (as_block(*found) if timed else as_block(found)), stats

    @staticmethod
    def _map(layout, knots: np.ndarray, block: np.ndarray, modes_range: float, free_zones: bool = True
             ) -> tuple[KnotMap, np.ndarray, np.ndarray]:
        """The leg's knots as offset + basis @ z: z the free sections' sine-mode values, then
        (``free_zones``) each zoned knot's move (rad) from its point, a row each, in
        `LegLayout.decode`'s arithmetic (else the moves are held, in the offset); the start
        z0 (P, 6), and the box's half-widths (P, 6)."""
        k, zones = layout.k, layout.zone_anchors if free_zones else []
        modes = k * len(layout.free)
        offset = knots.copy()
        basis = np.zeros((len(knots), modes + len(zones)))
        shifts = layout.zone_shifts(block[None])[0]
        for slot, j in enumerate(layout.free):
            first = layout.leg.sections[j][1]
            k0 = layout.anchor_knot[first]
            offset[k0 + 1:k0 + 1 + k] = layout.base_via[j]
            for zone, weight in layout.zone_weights.get(j, ()):
                if free_zones:
                    basis[k0 + 1:k0 + 1 + k, modes + zone] = weight
                else:
                    offset[k0 + 1:k0 + 1 + k] = offset[k0 + 1:k0 + 1 + k] + weight[:, None] * shifts[zone]
            basis[k0 + 1:k0 + 1 + k, slot * k:(slot + 1) * k] = modes_range * layout.basis
        scales = np.ones((modes + len(zones), 6))
        for zone, anchor in enumerate(zones):
            offset[layout.anchor_knot[anchor]] = layout.leg.anchors[anchor]
            basis[layout.anchor_knot[anchor], modes + zone] = 1.0
            scales[modes + zone] = layout.leg.zones[anchor].scale
        z0 = np.vstack([block[:layout.modes_size].reshape(-1, 6), shifts[:len(zones)]])
        return KnotMap(offset, basis), z0, scales


def _added(stats: PolishStats, more: PolishStats) -> PolishStats:
    """The work of two polishes."""
    fields = ("iterations", "solves", "configurations", "refused", "seconds", "trials", "stalled")
    return PolishStats(*(getattr(stats, f) + getattr(more, f) for f in fields))
