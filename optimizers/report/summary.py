"""The plan's human-readable report, and why an episode is infeasible, in true words."""

from __future__ import annotations

from aubo_env.scenario.scenario import Scenario
from optimizers.planning.planner import EXACT_DT, Plan
from optimizers.planning.verdict import margins_of


def _s(seconds: float) -> str:
    """A time in seconds: 4 decimals, or 3 significant digits below a millisecond (a tiny
    move's 3.18e-05 s is not "0.0000 s")."""
    return f"{seconds:.4f} s" if abs(seconds) >= 1e-3 or seconds == 0 else f"{seconds:.3g} s"


def _clearance_text(clearance: float, scenario: Scenario) -> str:
    return "no obstacles" if not scenario.obstacles else f"obstacle {clearance:.4f} m"


def _kinds(sc: Scenario) -> str:
    """" (2 boxes, 1 sphere)" for a scenario with more than spheres; "" otherwise."""
    counts: dict[str, int] = {}
    for o in sc.obstacles:
        counts[o.kind] = counts.get(o.kind, 0) + 1
    if set(counts) <= {"sphere"}:
        return ""
    return " (" + ", ".join(f"{n} {k}{'es' if k == 'box' and n > 1 else 's' if n > 1 else ''}"
                            for k, n in counts.items()) + ")"


def motion_lines(check: dict | None, limits, tool) -> list[str]:
    """The summary's lines of the jerk and TCP speed re-check (``check``: a
    `motion_recheck` record; none without one)."""
    if check is None:
        return []
    jerk, ratio = check["peak_jerk_rad_s3"], check["jerk_ratio"]
    j = max(range(6), key=lambda i: jerk[i] if ratio is None else ratio[i])
    every = f"every {check['dt_s'] * 1e3:g} ms"
    text = f"peak jerk           {jerk[j]:.4g} rad/s^3 {every}"
    if ratio is not None:
        text += f", {ratio[j]:.3f} of the limit (joint {j + 1}); zero acceleration at every stop"
    else:
        inside = check.get("spline_peak_jerk_rad_s3")
        between = "" if inside is None else f", at most {max(inside):.4g} rad/s^3 between them"
        text += f" (joint {j + 1}; no jerk limit: the acceleration steps at the stops{between})"
    point = "TCP" if tool is not None else "flange"
    speed = check["peak_tcp_speed_m_s"]
    tcp = f"{'peak ' + point + ' speed':<20}{speed:.4f} m/s {every}"
    if check["tcp_speed_ratio"] is not None:
        tcp += f", {check['tcp_speed_ratio']:.4f} of the {limits.tcp_speed:g} m/s limit"
        certified = check.get("certified_tcp_speed_m_s")
        if certified is not None:
            tcp += f" (certified at most {certified:.4f} m/s at every instant)"
    else:
        tcp += " (no TCP speed limit)"
    return [text, tcp]


def summary(p: Plan) -> str:
    """The human-readable report of a plan (its figures are the output trajectory's, the one
    the files hold)."""
    vel, acc = p.output_peak_ratios
    exact = p.output_exact_clearances
    out = p.output
    margins = margins_of(p.settings)
    margin, own_margin = margins["obstacle"], margins["self"]
    sc = p.scenario
    kind = "cubic spline" if p.retimed is None else "TOPP-RA re-timing of the cubic's path: no longer cubic"
    if p.source == "direct cubic":
        kind = ("the direct rest-to-rest cubic, no via point" if p.retimed is None
                else "TOPP-RA re-timing of the direct cubic's path: no longer cubic")
    lines = [
        f"scenario            {sc.name}: {len(sc.obstacles) or 'no'} obstacle"
        f"{'' if len(sc.obstacles) == 1 else 's'}{_kinds(sc)}",
        f"arm                 {sc.collision.envelope.describe()}",
        f"tool                {sc.tool.describe() if sc.tool is not None else 'none (the bare flange)'}",
        f"optimiser           {p.settings['optimizer']}, {p.evaluations} evaluations"
        + (f" ({p.ik['probe_episodes']} of them branch probes)" if (p.ik or {}).get("probe_episodes") else "")
        + f", seed {p.settings['seed']}",
    ]
    if p.settings.get("fast_path"):
        fast = p.settings["fast_path"]
        lines.append(f"fast path           {'taken' if fast['taken'] else 'not taken'}: "
                     f"{fast['library'] or 'no library'}; {fast['why']}")
    if p.settings.get("converged"):
        lines.append(f"converged           {p.settings['converged']}")
    if p.settings.get("stopped"):
        lines.append(f"stopped early       {p.settings['stopped']}; the plan is the best strict one found")
    for end, e in sc.poses.items():
        lines.append(f"{end + ' pose':<20}{e.describe()}: {e.reason}")
    if p.policy is not None:
        pol = p.policy
        verdict = (f"{pol['duration_s']:.4f} s, feasible" if pol["feasible"]
                   else f"infeasible: it {pol['infeasible_because']}")
        best = pol["optimizer_duration_s"]
        other = "nothing feasible" if best is None else f"{best:.4f} s"
        chosen = {"policy": "the policy's trajectory is the plan",
                  "optimizer": "the optimiser's trajectory is the plan",
                  "fast path": "the polished stored plan is the plan (the fast path)",
                  "direct cubic": "the direct cubic is the plan"}.get(p.source, f"the {p.source}'s plan")
        lines.append(f"policy              {pol['path'] or 'given model'}: {verdict}; {pol['used_as']}; "
                     f"optimiser {other}: {chosen}")
    lines += [
        f"motion time         {_s(out.duration)} ({kind})",
        "verdict             feasible: collision-free and within the joint limits"
        + (f", clear of obstacles and the floor by the {margin:g} m margin" if margin > 0 else "")
        + (f", of itself by {own_margin:g} m" if own_margin > 0 else ""),
        f"clearance           measured by PyBullet every {EXACT_DT * 1e3:.0f} ms: "
        f"{_clearance_text(exact[0], sc)}, floor {exact[1]:.4f} m, self {exact[2]:.4f} m",
        f"guaranteed          at every instant at least {_clearance_text(p.info['min_clearance'], sc)}, "
        f"floor {p.info['floor_clearance']:.4f} m, self {p.info['self_clearance']:.4f} m (certified lower "
        "bounds, as tight as the verdict needs" + (", on the path" if p.retimed is not None else "") + ")",
        f"peak velocity       {vel.max():.3f} of the limit (joint {int(vel.argmax()) + 1})",
        f"peak acceleration   {acc.max():.3f} of the limit (joint {int(acc.argmax()) + 1})",
        *motion_lines(getattr(p, "motion_check", None), sc.limits, sc.tool),
        f"lower bound         {_s(p.bound_s)} (each joint alone, bang-bang at its limits); "
        f"ours is {out.duration / p.bound_s:.3f}x",
    ]
    direct = f"direct cubic        {_s(p.direct_s)}, "
    direct_margin = margins[p.direct_clearance_kind]
    if p.direct_clearance < 0:
        direct += f"collides ({p.direct_clearance_kind} clearance {p.direct_clearance:.4f} m)"
    elif p.direct_clearance < direct_margin:
        direct += (f"collision-free but below the {direct_margin:g} m margin ({p.direct_clearance_kind} "
                   f"clearance {p.direct_clearance:.4f} m)")
    else:
        direct += "collision-free"
    if p.source == "direct cubic":
        best = ("nothing feasible" if p.optimizer_s is None
                else f"nothing faster (its best: {p.optimizer_s:.4f} s)")
        direct += f": it is the plan; the optimiser found {best}"
    lines.append(direct)
    if p.retiming is not None and p.retimed is None:
        r = p.retiming
        lines.append(f"re-timing           TOPP-RA on the same path: {r['duration_s']:.4f} s, "
                     f"{-r['saved_s']:.4f} s slower than the cubic (solved on a grid of path points, then "
                     "stretched to keep the limits between them): the files hold the cubic")
    if p.retimed is not None:
        cv, ca = p.peak_ratios
        lines.append(f"the cubic itself    {p.trajectory.duration:.4f} s (cubic / TOPP-RA = "
                     f"{p.trajectory.duration / p.retimed.duration:.3f}: the re-timing saves "
                     f"{p.retiming['saved_s']:.4f} s and is what the files hold), peak velocity "
                     f"{cv.max():.3f}, acceleration {ca.max():.3f}; PyBullet "
                     f"{_clearance_text(p.exact_clearances[0], sc)}")
    return "\n".join(lines)
