"""Baselines behind the same ask/tell interface, wrapped from well-kept libraries.

* ``cmaes``: CMA-ES from ``cma`` (pycma), started at the box centre with sigma0 = 0.3 of
  the box, bounded by its own boundary handler.
* ``de`` and ``pso``: differential evolution (``TwoPointsDE``) and particle swarm
  (``RealSpacePSO``: its plain ``PSO`` stalls on bounded arrays, 1.5e3 on a 5-D sphere where
  this one reaches 1e-14) from Nevergrad, asked a population at a time.
* ``random``: uniform random search, the floor every method must beat.
"""

from __future__ import annotations

import warnings

import numpy as np

from .base import AskTell


class CMAES(AskTell):
    name = "cmaes"

    def __init__(self, popsize: int | None = None, sigma0: float = 0.3) -> None:
        self.popsize, self.sigma0 = popsize, float(sigma0)

    def _setup(self) -> None:
        import cma

        options = {"bounds": [0.0, 1.0], "seed": self.seed + 1, "verbose": -9,
                   "maxfevals": self.budget}
        if self.popsize is not None:
            options["popsize"] = int(self.popsize)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            self.es = cma.CMAEvolutionStrategy(np.full(self.dim, 0.5), self.sigma0, options)
        self.batch_size = self.es.popsize
        self._asked = None

    def _ask_unit(self) -> np.ndarray:
        self._asked = self.es.ask()
        return np.array(self._asked)

    def _tell_unit(self, unit: np.ndarray, f: np.ndarray) -> None:
        self.es.tell(self._asked, list(f))


class _Nevergrad(AskTell):
    optimizer_name = ""

    def __init__(self, popsize: int = 30) -> None:
        if int(popsize) != popsize or popsize < 2:
            raise ValueError(f"popsize must be a whole number >= 2, got {popsize}")
        self.popsize = int(popsize)

    def _setup(self) -> None:
        import nevergrad as ng

        param = ng.p.Array(shape=(self.dim,), lower=0.0, upper=1.0)
        param.random_state = np.random.RandomState(self.seed)
        self.opt = ng.optimizers.registry[self.optimizer_name](
            parametrization=param, budget=self.budget, num_workers=self.popsize)
        self.batch_size = self.popsize

    def _ask_unit(self) -> np.ndarray:
        self._asked = [self.opt.ask() for _ in range(self.popsize)]
        return np.array([c.value for c in self._asked])

    def _tell_unit(self, unit: np.ndarray, f: np.ndarray) -> None:
        for candidate, cost in zip(self._asked, f, strict=True):
            self.opt.tell(candidate, float(cost))


class DifferentialEvolution(_Nevergrad):
    name = "de"
    optimizer_name = "TwoPointsDE"


class ParticleSwarm(_Nevergrad):
    name = "pso"
    optimizer_name = "RealSpacePSO"


class RandomSearch(AskTell):
    name = "random"

    def __init__(self, batch: int = 100) -> None:
        self.batch = int(batch)

    def _setup(self) -> None:
        self.batch_size = min(self.batch, self.budget)

    def _ask_unit(self) -> np.ndarray:
        return self.rng.random((self.batch_size, self.dim))

    def _tell_unit(self, unit: np.ndarray, f: np.ndarray) -> None:
        pass
