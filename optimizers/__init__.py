"""optimizers: BKA and its peers behind one ask/tell interface, and the planner built on them.

Layers, bottom first, each importing only from those below it (and from ``aubo_env``):
``search`` (ask/tell, BKA, peers, the driver), ``planning`` (the pipeline, the polish, the
planners), ``learn`` (RL, cloning, stored plans), ``report`` (files and summaries) and
``app`` (the command line, comparisons, sweeps).

    >>> from optimizers import EpisodeObjective, minimize
    >>> objective = EpisodeObjective()          # the paper task, minus the env's reward
    >>> best = minimize(objective, objective.bounds, "bka", budget=300, seed=0, progress=False)
    >>> best.evaluations
    300
"""

from optimizers.learn.fast import plan_fast
from optimizers.learn.policies import load_policy
from optimizers.planning.cycle_planner import plan_cycle
from optimizers.planning.many import plan_many
from optimizers.planning.planner import PlanningError, plan
from optimizers.search.base import AskTell
from optimizers.search.bka import BlackWingedKite
from optimizers.search.driver import OPTIMIZERS, OptimizeResult, make_optimizer, minimize
from optimizers.search.objective import EpisodeObjective
from optimizers.search.peers import CMAES, DifferentialEvolution, ParticleSwarm, RandomSearch

__all__ = [
    "CMAES", "OPTIMIZERS", "AskTell", "BlackWingedKite", "DifferentialEvolution", "EpisodeObjective",
    "OptimizeResult", "ParticleSwarm", "PlanningError", "RandomSearch", "load_policy", "make_optimizer",
    "minimize", "plan", "plan_cycle", "plan_fast", "plan_many",
]
