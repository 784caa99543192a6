"""``minimize``: drive any ask/tell optimiser over a batch objective, optionally on workers."""

from __future__ import annotations

import json
import os
import pickle
import time
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from aubo_env.files.atomic import atomic_write_bytes
from optimizers.search.base import AskTell
from optimizers.search.bka import BlackWingedKite
from optimizers.search.peers import CMAES, DifferentialEvolution, ParticleSwarm, RandomSearch

if TYPE_CHECKING:
    from tqdm import tqdm

OPTIMIZERS = {
    "bka": lambda: BlackWingedKite(variant="reference"),
    "bka-corrected": lambda: BlackWingedKite(variant="corrected"),
    "cmaes": CMAES,
    "de": DifferentialEvolution,
    "pso": ParticleSwarm,
    "random": RandomSearch,
}


#: Names the planners take that this layer cannot build: each needs a task (start, goal,
#: obstacles), which a bare objective and its bounds do not carry.  The value says where the
#: name works instead.
PLANNER_ONLY = {
    "pipeline": ("'pipeline' is a planner, not a search optimiser: it needs the task (start, goal, "
                 "obstacles), which minimize(fn, bounds) does not have. Use it by name in "
                 "optimizers.plan(scenario, 'pipeline') or optimizers.plan_cycle(cycle, 'pipeline') or "
                 "'aubo-kite optimize --optimizer pipeline', or pass the object: "
                 "minimize(objective, objective.bounds, make_pipeline(scenario)) with "
                 "make_pipeline from optimizers.planning and an objective built with "
                 "EpisodeObjective(scenario=scenario, **pipeline_env_kwargs())"),
}


def make_optimizer(optimizer: str | AskTell) -> AskTell:
    """An optimiser instance from a name in [`OPTIMIZERS`][optimizers.search.driver.OPTIMIZERS], or the
    instance itself.

    A planner's name (`PLANNER_ONLY`: ``"pipeline"``) raises ``ValueError`` saying
    where that name works."""
    if isinstance(optimizer, AskTell):
        return optimizer
    if optimizer in PLANNER_ONLY:
        raise ValueError(PLANNER_ONLY[optimizer])
    if optimizer not in OPTIMIZERS:
        raise ValueError(f"unknown optimizer {optimizer!r}; choose from {sorted(OPTIMIZERS)}")
    return OPTIMIZERS[optimizer]()


@dataclass
class OptimizeResult:
    """The best point ``x`` and cost ``f``, evaluations used, and ``history``
    (evaluations so far, best cost so far) after each batch."""

    x: np.ndarray
    f: float
    evaluations: int
    history: list[tuple[int, float]] = field(default_factory=list)
    optimizer: str = ""
    seed: int = 0
    #: Why the run ended before its budget ("time limit"), or None.
    stopped: str | None = None


def _evaluate(fn, x: np.ndarray, executor: Executor | None, workers: int) -> np.ndarray:
    if executor is None:
        return np.asarray(fn(x), dtype=float)
    chunks = np.array_split(x, min(workers, len(x)))
    # Results come back in submission order, so the run equals the sequential one.
    futures = [executor.submit(fn, chunk) for chunk in chunks]
    return np.concatenate([np.asarray(f.result(), dtype=float) for f in futures])


def _normal_key(run_key) -> dict | None:
    """``run_key`` as plain JSON data (lists, not arrays or tuples), comparable with ``==``."""
    if run_key is None:
        return None
    return json.loads(json.dumps(run_key, sort_keys=True, default=lambda v: np.asarray(v).tolist()))


def _describe(value) -> str:
    text = json.dumps(value, sort_keys=True)
    return text if len(text) <= 60 else text[:57] + "..."


def _save_checkpoint(path: Path, opt: AskTell, run_key: dict | None = None) -> None:
    # pycma draws from numpy's global generator: its state is part of the run's state.
    state = {"optimizer": opt, "numpy_global": np.random.get_state(),  # noqa: NPY002
             "run_key": run_key}
    atomic_write_bytes(path, pickle.dumps(state))


def _load_checkpoint(path: Path, fresh: AskTell, run_key: dict | None = None) -> AskTell:
    try:
        with open(path, "rb") as fh:
            state = pickle.load(fh)
        opt = state["optimizer"]
    except (OSError, EOFError, pickle.UnpicklingError, KeyError, TypeError, AttributeError,
            ModuleNotFoundError) as error:
        raise ValueError(f"checkpoint {path} cannot be read ({type(error).__name__}: {error}); "
                         "remove it or change --out") from None
    if run_key is not None:
        stored = state.get("run_key")
        if stored is None:
            raise ValueError(f"checkpoint {path} belongs to another run: it does not record what run "
                             "wrote it (an older version's); remove it or change --out")
        if stored != run_key:
            differ = sorted(k for k in set(stored) | set(run_key) if stored.get(k) != run_key.get(k))
            what = "; ".join(f"{k}: {_describe(stored.get(k))} there, {_describe(run_key.get(k))} here"
                             for k in differ)
            raise ValueError(f"checkpoint {path} belongs to another run ({what}); remove it or change "
                             "--out")
    same = (opt.name, opt.seed, opt.budget, opt.dim) == (fresh.name, fresh.seed, fresh.budget, fresh.dim)
    if not same or not (np.array_equal(opt.lower, fresh.lower) and np.array_equal(opt.upper, fresh.upper)):
        raise ValueError(f"checkpoint {path} belongs to another run ({opt.name}, seed {opt.seed}, "
                         f"budget {opt.budget}); remove it or change --out")
    np.random.set_state(state["numpy_global"])  # noqa: NPY002
    return opt


def minimize(fn: Callable[[np.ndarray], ArrayLike], bounds: ArrayLike, optimizer: str | AskTell = "bka",
             budget: int = 30_030, seed: int = 0, executor: Executor | None = None, progress: bool = True,
             checkpoint: str | Path | None = None, checkpoint_every: int = 20, resume: bool = False,
             x0: np.ndarray | None = None, callback: Callable[[AskTell], object] | None = None,
             run_key: dict | None = None, deadline: float | None = None,
             bar: tqdm | None = None) -> OptimizeResult:
    """Minimise ``fn`` over the box ``bounds`` with at most ``budget`` evaluations.

    ``fn`` takes a batch (n, d) and returns costs (n,).  With ``executor`` (any
    ``concurrent.futures.Executor``) each batch is split over its workers; ``fn`` must
    then pickle (an [`EpisodeObjective`][optimizers.search.objective.EpisodeObjective] does, building its
    environment once per worker).  Only whole batches run: a budget that leaves part of a
    population over leaves it unused.  Same seed, same result, with or without an executor.

    With ``checkpoint`` (a file path) the whole optimiser state is written there
    atomically every ``checkpoint_every`` batches and at the end; ``resume=True`` continues
    from it, so a run killed at any point ends with the result of the uninterrupted run.
    The file is a pickle: load only your own.  ``run_key``, a JSON-able mapping of
    everything that defines the run beyond the optimiser's own state (the task, the env
    settings, the package version...: [`plan`][optimizers.planning.planner.plan] passes one), is
    stored with it, and resuming from a checkpoint whose key differs (or that has none)
    raises ``ValueError`` naming what differs.  ``x0`` warm-starts the optimisers that
    support it (see [`AskTell.start`][optimizers.search.base.AskTell.start]).

    ``callback(opt)``, when given, is called with the optimiser after each told batch (and
    after that batch's checkpoint, if one is due): to log, plot or watch a run.  Its return
    value is ignored.

    ``deadline`` (a ``time.monotonic()`` instant, s): no batch but the first starts after
    it; the result then says ``stopped="time limit"``.  An optimiser with a
    ``polish_deadline`` attribute (the pipeline) gets the instant, so a polish running
    then ends its solves too.  ``bar``: a progress bar (tqdm) to advance instead
    of one of the run's own (a caller running several searches on one budget).  BLAS is
    held to one thread while the loop runs: on these small matrices its threads only add
    CPU time.
    """
    opt = make_optimizer(optimizer).start(bounds, seed, budget, x0)
    checkpoint = None if checkpoint is None else Path(checkpoint)
    if int(checkpoint_every) != checkpoint_every or checkpoint_every < 1:
        raise ValueError(f"checkpoint_every must be a whole number >= 1, got {checkpoint_every}")
    if resume and checkpoint is None:
        raise ValueError("resume needs a checkpoint path")
    run_key = _normal_key(run_key)
    if resume and checkpoint.exists():
        opt = _load_checkpoint(checkpoint, opt, run_key)
    if deadline is not None and hasattr(opt, "polish_deadline"):
        opt.polish_deadline = deadline  # its polish ends its solves then, too (a resumed copy: this clock's)
    workers = getattr(executor, "_max_workers", None) or os.cpu_count() or 1
    own_bar = bar is None and progress
    if own_bar:
        from tqdm.auto import tqdm

        bar = tqdm(total=opt.budget, initial=opt.evaluations, desc=opt.name, unit="eval", leave=False,
                   disable=None)
    elif bar is not None and opt.evaluations:
        bar.update(opt.evaluations)  # a resumed run's batches count on the shared bar too
    batches, stopped = 0, None
    from threadpoolctl import threadpool_limits

    blas = threadpool_limits(limits=1, user_api="blas")
    try:
        while opt.evaluations + opt.batch_size <= opt.budget:
            if deadline is not None and batches and time.monotonic() >= deadline:
                stopped = "time limit"
                break
            x = opt.ask()
            f = _evaluate(fn, x, executor, workers)
            if f.shape != (len(x),):
                raise ValueError(f"objective returned shape {f.shape} for a batch of {len(x)}")
            opt.tell(x, f)
            batches += 1
            if checkpoint is not None and batches % checkpoint_every == 0:
                _save_checkpoint(checkpoint, opt, run_key)
            if callback is not None:
                callback(opt)
            if bar is not None:
                bar.update(len(x))
                bar.set_postfix(best=f"{opt.best_f:.4f}")
    finally:
        blas.restore_original_limits()
        if own_bar:
            bar.close()
    if checkpoint is not None:
        _save_checkpoint(checkpoint, opt, run_key)
    return OptimizeResult(opt.best_x, opt.best_f, opt.evaluations, list(opt.history), opt.name, seed,
                          stopped)
