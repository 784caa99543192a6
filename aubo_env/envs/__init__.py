from .trajectory_env import AuboTrajectoryEnv
from .vector_env import AuboTrajectoryVectorEnv

__all__ = ["AuboTrajectoryEnv", "AuboTrajectoryVectorEnv"]
