"""The collision check: clearances of joint configurations
([`CollisionModel`][aubo_env.check.collision.CollisionModel]), the
certified continuous-time check of whole motions
([`ClearanceCheck`][aubo_env.check.continuous.ClearanceCheck],
[`trajectory_clearances`][aubo_env.check.continuous.trajectory_clearances]), the certified TCP speed
([`tcp_speed_bound`][aubo_env.check.tcp_speed.tcp_speed_bound]), and
PyBullet's exact re-check (``aubo_env.check.sim``, imported on first use: it loads PyBullet),
whose scenes a closed env leaves for the next (``aubo_env.check.scene_pool``).

Clearance is distance minus radii, in metres; negative means penetration.

    >>> import numpy as np
    >>> from aubo_env.check import configuration_clearances
    >>> from aubo_env.geometry import Sphere
    >>> obstacle, floor, own = configuration_clearances(np.zeros(6), [Sphere((0.5, 0.0, 0.5), 0.1)], 0.05)
    >>> bool(obstacle > 0 and floor > 0 and own > 0)
    True
"""

from aubo_env.check.collision import CollisionModel, as_model, configuration_clearances, is_table
from aubo_env.check.continuous import ClearanceCheck, trajectory_clearances
from aubo_env.check.kinds import CLEARANCE_KINDS, MODELS
from aubo_env.check.tcp_speed import SpeedCheck, tcp_speed_bound

__all__ = ["CLEARANCE_KINDS", "MODELS", "ClearanceCheck", "CollisionModel", "SpeedCheck", "as_model",
           "configuration_clearances", "is_table", "tcp_speed_bound", "trajectory_clearances"]
