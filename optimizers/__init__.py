"""optimizers: BKA and peers behind one ask/tell interface, and the episode-planning job."""

from .base import AskTell
from .bka import BlackWingedKite
from .driver import OPTIMIZERS, OptimizeResult, make_optimizer, minimize
from .objective import EpisodeObjective
from .peers import CMAES, DifferentialEvolution, ParticleSwarm, RandomSearch

__all__ = [
    "CMAES", "OPTIMIZERS", "AskTell", "BlackWingedKite", "DifferentialEvolution", "EpisodeObjective",
    "OptimizeResult", "ParticleSwarm", "RandomSearch", "make_optimizer", "minimize",
]
