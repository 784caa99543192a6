"""Plots of a plan: the 3D path with the obstacles (seed Fig. 2), joint curves with the
limits (Fig. 3), and the convergence curve.  Matplotlib, Agg backend, PNG files."""

from __future__ import annotations

import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from aubo_env.files import atomic_write_bytes  # noqa: E402
from aubo_env.robot import forward_kinematics  # noqa: E402


def save_png(fig, path: Path, dpi: int = 110) -> Path:
    """Write ``fig`` to ``path`` as PNG atomically, and close it."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    atomic_write_bytes(path, buffer.getvalue())
    return path


def plot_path(plan, path: Path) -> Path:
    traj, sc = plan.trajectory, plan.scenario
    t = np.linspace(0.0, traj.duration, 300)
    origins = forward_kinematics(traj.sample(t)[0])
    fig = plt.figure(figsize=(7, 6))
    ax = fig.add_subplot(projection="3d")
    ax.plot(*origins[:, -1].T, color="tab:blue", lw=2, label="flange path")
    for k, frac in enumerate(np.linspace(0, 1, 5)):
        arm = origins[int(frac * (len(t) - 1))]
        ax.plot(*arm.T, "-o", color=plt.cm.viridis(frac), lw=3, ms=3, alpha=0.8,
                label="arm at t = 0, T/4, ... T" if k == 0 else None)
    u, v = np.mgrid[0:2 * np.pi:24j, 0:np.pi:12j]
    for sphere in sc.obstacles:
        c, r = np.asarray(sphere.center), sphere.radius
        ax.plot_surface(c[0] + r * np.cos(u) * np.sin(v), c[1] + r * np.sin(u) * np.sin(v),
                        c[2] + r * np.cos(v), color="tab:red", alpha=0.35, linewidth=0)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_box_aspect((1, 1, 0.8))
    ax.set_title(f"Flange path, {traj.duration:.3f} s; obstacles in red")
    ax.legend(loc="upper left", fontsize=8)
    return save_png(fig, path)


def plot_joints(plan, path: Path) -> Path:
    traj, limits = plan.output, plan.scenario.limits
    t = np.linspace(0.0, traj.duration, 600)
    curves = traj.sample(t)
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    names = ("angle (rad)", "velocity (rad/s)", "acceleration (rad/s^2)")
    bounds = (limits.position, limits.velocity, limits.acceleration)
    for ax, values, name, bound in zip(axes, curves, names, bounds, strict=True):
        for j in range(6):
            color = f"C{j}"
            ax.plot(t, values[:, j], color=color, label=f"joint {j + 1}")
            if name != "angle (rad)":
                ax.axhline(bound[j], color=color, ls=":", lw=0.8)
                ax.axhline(-bound[j], color=color, ls=":", lw=0.8)
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    for tb in getattr(traj, "breakpoints", [0.0, 0.0])[1:-1]:
        for ax in axes:
            ax.axvline(tb, color="grey", lw=0.6, ls="--")
    axes[0].legend(ncol=6, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, 1.25))
    kind = "cubic spline" if getattr(traj, "cubic", True) else "TOPP-RA re-timing, not cubic"
    axes[0].set_title(f"{kind}, {traj.duration:.3f} s", pad=28)
    axes[-1].set_xlabel("time (s); dashed: via points; dotted: velocity and acceleration limits "
                       "(the +-175 deg position limits lie off the plot)")
    return save_png(fig, path)


def plot_convergence(plan, path: Path) -> Path:
    evals, best = np.array(plan.result.history).T
    fig, ax = plt.subplots(figsize=(7, 4))
    # Costs above the time limit belong to infeasible trajectories: not motion times.
    feasible = best <= plan.settings["time_limit_s"]
    ax.plot(evals[feasible], best[feasible], color="tab:blue", label="best feasible motion time")
    if not feasible.all():
        ax.axvline(evals[feasible][0], color="tab:orange", lw=0.8, ls=":", label="first feasible")
    ax.axhline(plan.bound_s, color="k", ls="--", lw=1, label="bang-bang lower bound")
    ax.set_xlabel("evaluations")
    ax.set_ylabel("best motion time (s)")
    ax.set_yscale("log")
    ax.set_title(f"{plan.settings['optimizer']}: {plan.result.f:.4f} s after "
                 f"{plan.result.evaluations} evaluations")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    return save_png(fig, path)


def plot_all(plan, out: Path) -> list[Path]:
    return [plot_path(plan, out / "path3d.png"), plot_joints(plan, out / "joints.png"),
            plot_convergence(plan, out / "convergence.png")]
