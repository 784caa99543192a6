from .cycle_env import AuboCycleEnv
from .trajectory_env import AuboTrajectoryEnv
from .vector_env import AuboTrajectoryVectorEnv

__all__ = ["AuboCycleEnv", "AuboTrajectoryEnv", "AuboTrajectoryVectorEnv"]
