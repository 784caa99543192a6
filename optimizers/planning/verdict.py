"""An episode's clearances by kind, and why it is infeasible, in words that are true."""

from __future__ import annotations

from aubo_env.collision import CLEARANCE_KINDS


def by_kind(info: dict) -> dict:
    """An episode's (or info's) clearances by kind of :data:`CLEARANCE_KINDS`; the obstacle
    one is stored as ``min_clearance``."""
    return {k: info["min_clearance" if k == "obstacle" else f"{k}_clearance"] for k in CLEARANCE_KINDS}


def margins_of(env_kwargs: dict) -> dict:
    """The margin (m) each kind of :data:`CLEARANCE_KINDS` must keep under these env settings."""
    margin = env_kwargs.get("clearance_margin", 0.0)
    return {"obstacle": margin, "floor": margin, "self": env_kwargs.get("self_margin", 0.0)}


def infeasible_reason(info: dict, env_kwargs: dict) -> str:
    """Why an episode is infeasible, in words that are true: a contact, a clearance below
    its margin without contact, or the limits."""
    if not info["collision"]:
        return f"breaks the joint limits (limit ratio {info['limit_ratio']:.3f})"
    clearances, margins = by_kind(info), margins_of(env_kwargs)
    kind = max(clearances, key=lambda k: margins[k] - clearances[k])
    if clearances[kind] < 0:
        return f"collides ({kind} clearance {clearances[kind]:.4f} m)"
    return (f"does not collide but comes within {clearances[kind]:.4f} m ({kind}), below the "
            f"{margins[kind]:g} m margin")
