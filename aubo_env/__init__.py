"""aubo_env: collision-free, time-optimal cubic trajectories for the AUBO-i5, as a Gymnasium env.

Data flows one way: robot model -> trajectory -> collision/limits -> episode -> env.
``import aubo_env`` registers ``AuboTrajectory-v0`` (the paper scenario) and
``AuboTrajectoryRandom-v0`` (a new random scenario of spheres at each reset) and
``AuboTrajectoryRandomCell-v0`` (a new random work cell: a table, boxes, cylinders, walls)
and ``AuboCycle-v0`` (a whole cycle of stops, pass points and straight approach moves as one
episode, :mod:`aubo_env.cycle`).
"""

from gymnasium.envs.registration import register

from .continuous import ClearanceCheck
from .episode import Episode, EpisodeConfig
from .obstacles import Box, Cylinder, HalfSpace, Sphere
from .robot import JointLimits, flange_pose, forward_kinematics
from .scenario import Scenario, paper_scenario, random_scenario
from .trajectory import CubicTrajectory, bang_bang_time, direct_cubic

__version__ = "0.6.2"

register(
    id="AuboTrajectory-v0",
    entry_point="aubo_env.envs:AuboTrajectoryEnv",
    vector_entry_point="aubo_env.envs:AuboTrajectoryVectorEnv",
)
register(
    id="AuboTrajectoryRandom-v0",
    entry_point="aubo_env.envs:AuboTrajectoryEnv",
    vector_entry_point="aubo_env.envs:AuboTrajectoryVectorEnv",
    kwargs={"random_scenarios": True},
)
register(
    id="AuboTrajectoryRandomCell-v0",
    entry_point="aubo_env.envs:AuboTrajectoryEnv",
    vector_entry_point="aubo_env.envs:AuboTrajectoryVectorEnv",
    kwargs={"random_scenarios": True, "obstacle_kinds": "all", "max_obstacles": 6},
)

register(
    id="AuboCycle-v0",
    entry_point="aubo_env.envs:AuboCycleEnv",
)

__all__ = [
    "Box", "ClearanceCheck", "CubicTrajectory", "Cylinder", "Episode", "EpisodeConfig", "HalfSpace",
    "JointLimits", "Scenario",
    "Sphere", "bang_bang_time", "direct_cubic", "flange_pose", "forward_kinematics",
    "paper_scenario", "random_scenario",
]
