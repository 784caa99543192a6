"""Mutations of the cycle layer's files (`aubo_env/cycle/`) added since the list split:
fly-by zones.  `mutation_list.py` adds them to MUTATIONS."""

from __future__ import annotations

from mutation import Mutation

CYCLE_MUTATIONS = [
    # Fly-by zones (issue 35): the episode holds a zoned knot within its zone; refusals.
    Mutation("the episode lets a zoned knot leave its zone", "aubo_env/cycle/episode.py",
             "            off_zone = zone > ZONE_SLACK\n", "            off_zone = zone > np.inf\n",
             ("tests/cycle/test_zones.py::test_the_episode_holds_a_zoned_knot_within_its_zone",)),
    Mutation("zones that reach their neighbour accepted", "aubo_env/cycle/zones.py",
             "                if gap < room:\n", "                if gap < 0.0:\n",
             ("tests/cycle/test_zones.py::test_a_zone_that_reaches_the_next_point_or_its_zone_is_refused",
              "tests/cycle/test_zones.py::test_a_joint_zone_wider_than_the_gap_to_its_neighbour_is_refused")),
    Mutation("a zone's box passes the joint limits", "aubo_env/cycle/zones.py",
             "        return Zone(point.index, \"joints\", 0.0, angle, q, tcp, np.minimum(ZONE_SLACK * angle, room))\n",
             "        return Zone(point.index, \"joints\", 0.0, angle, q, tcp, np.full(6, ZONE_SLACK * angle))\n",
             ("tests/cycle/test_zones.py::test_each_joint_alone_at_its_box_edge_stays_within_the_zone_and_the_limits",)),
    Mutation("a zone's passage re-checked at its knot alone", "aubo_env/cycle/passages.py",
             "            ratios = zone.ratio(q)\n", "            ratios = zone.ratio(q) * 0.0 + zone.ratio(traj.knots[knot])\n",
             ("tests/cycle/test_zones.py::test_a_planned_pose_zone_is_passed_within_it_at_1_ms",)),
    Mutation("the relaxed bound keeps a zoned knot", "aubo_env/cycle/legs.py",
             "        out[list(self.zones)] = False\n", "        pass\n",
             ("tests/cycle/test_zones.py::test_the_relaxed_bound_leaves_a_zoned_knot_out",)),
    # The cycle's legs' polish goes on from a cut solve's clean best (issue 35, its speed).
    Mutation("a resumed polish restarts each failed solve", "optimizers/planning/polish.py",
             "            if resume and ok and best is not None and best[1] == float(new[-1]) and new[-1] <= z[-1]:\n",
             "            if False:\n",
             ("tests/planning/test_polish.py::test_a_resumed_polish_goes_on_from_a_cut_solves_clean_best",)),
    Mutation("the cycle's legs polished without resuming", "optimizers/planning/cycle_polish.py",
             "    def __init__(self, episode, timed: bool = True, resume: bool = True) -> None:\n",
             "    def __init__(self, episode, timed: bool = True, resume: bool = False) -> None:\n",
             ("tests/planning/test_cycle_polish.py::test_a_legs_polish_goes_on_from_a_cut_solves_clean_best",)),
    # The relaxed bound: the joints pass each knot at one instant (issue 35).
    Mutation("the relaxed bound with each joint alone", "aubo_env/cycle/bounds.py",
             "    return float((to_knot + from_knot).max())\n", "    return float(from_knot[0])\n",
             ("tests/cycle/test_cycle_bounds.py::test_the_joints_pass_a_knot_at_one_instant_as_brute_force_says",)),
    Mutation("the relaxed bound stops at every knot", "aubo_env/cycle/bounds.py",
             "    return np.where(d < v**2 / (2.0 * a), np.sqrt(2.0 * d / a), d / v + v / (2.0 * a))\n",
             "    return np.where(d < v**2 / a, 2.0 * np.sqrt(d / a), d / v + v / a)\n",
             ("tests/cycle/test_cycle_bounds.py::test_the_joints_pass_a_knot_at_one_instant_as_brute_force_says",)),
    # Under a TCP speed limit the polish holds the timing: the stages stall later.
    Mutation("a cycle under a TCP limit stalls as early as any", "optimizers/planning/cycle_pipeline.py",
             "        kwargs.setdefault(\"held_timing\", episode.cycle.cell.limits.tcp_speed is not None)\n",
             "        kwargs.setdefault(\"held_timing\", False)\n",
             ("tests/planning/test_cycle_shares.py::test_a_stage_without_gain_ends_after_its_stall_and_later_under_a_tcp_limit",)),
    Mutation("the held timing's stall is the plain one", "optimizers/planning/cycle_pipeline.py",
             "        stall = STALL_BATCHES_HELD_TIMING if self.held_timing else STALL_BATCHES\n",
             "        stall = STALL_BATCHES\n",
             ("tests/planning/test_cycle_shares.py::test_a_stage_without_gain_ends_after_its_stall_and_later_under_a_tcp_limit",)),
    Mutation("a cycle leg resumes with its timing held", "optimizers/planning/cycle_polish.py",
             "        same = {\"delta\": delta, \"resume\": self.resume and timed, \"fractions\": fractions,\n",
             "        same = {\"delta\": delta, \"resume\": self.resume, \"fractions\": fractions,\n",
             ("tests/planning/test_cycle_polish.py::test_a_legs_polish_goes_on_from_a_cut_solves_clean_best",)),
]
