"""Learning: the Stable-Baselines3 baseline (PPO, SAC, TD3), behaviour cloning from the
pipeline's plans, a library of stored plans, the fast path that polishes one
([`plan_fast`][optimizers.learn.fast.plan_fast]), and plan selectors that pick one in a forward
pass.  Everything but the plan library needs the ``rl`` extra (torch, Stable-Baselines3),
imported on first use.

    >>> from optimizers.learn import load_policy
    >>> library = load_policy("models/cell_library/expert_plans.jsonl")   # no torch needed
    >>> type(library).__name__
    'PlanLibrary'
"""

from optimizers.learn.fast import library_for, plan_fast
from optimizers.learn.library import PlanLibrary
from optimizers.learn.policies import algorithm_of, episode_kwargs, load, load_policy
from optimizers.learn.rl import evaluate_policy, load_hyperparams, train
from optimizers.learn.tasks import CELL_SLOTS, ENV_KWARGS, expert_task, held_out_task

__all__ = ["CELL_SLOTS", "ENV_KWARGS", "PlanLibrary", "algorithm_of", "episode_kwargs", "evaluate_policy",
           "expert_task", "held_out_task", "library_for", "load", "load_hyperparams", "load_policy",
           "plan_fast", "train"]
