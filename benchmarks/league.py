"""The optimiser league on the CEC-2022 suite (``opfunu`` ships its shift and rotation data).

Full mode: D = 10 and 20 at the standard budgets (200,000 and 1,000,000 evaluations),
30 runs each (``run.py --full``: days on two cores).  Reduced mode (the default): D = 10
and 20 at 1,000 x D evaluations, 3 runs.  Error = f - f*; mean and standard deviation per function,
then each optimiser's average rank over the functions.
"""

from __future__ import annotations

import importlib.resources
import sys
import types

import numpy as np
from common import RESULTS, ResultLog, markdown_table
from tqdm.auto import tqdm

from optimizers import minimize

OPTIMIZERS = ("bka", "bka-corrected", "cmaes", "de", "pso", "random")


def _cec2022():
    # opfunu imports pkg_resources (gone from recent setuptools) for one call: give it that call.
    if "pkg_resources" not in sys.modules:
        shim = types.ModuleType("pkg_resources")
        shim.resource_filename = lambda package, path: str(importlib.resources.files(package) / path)
        sys.modules["pkg_resources"] = shim
    from opfunu.cec_based import cec2022

    return cec2022


def _problem(number: int, dim: int):
    problem = getattr(_cec2022(), f"F{number}2022")(ndim=dim)

    def batch(x: np.ndarray) -> np.ndarray:
        return np.array([problem.evaluate(row) for row in x]) - problem.f_global

    return batch, problem.bounds


def run(mode: str = "reduced") -> str:
    if mode == "full":
        settings, runs = [(10, 200_000), (20, 1_000_000)], 30
    elif mode == "reduced":
        settings, runs = [(10, 10_000), (20, 20_000)], 3
    else:  # quick
        settings, runs = [(10, 600)], 1
    functions = range(1, 13) if mode != "quick" else range(1, 3)
    log = ResultLog(RESULTS / f"league_{mode}.jsonl")
    out = []
    for dim, budget in settings:
        jobs = [(f, o, r) for f in functions for o in OPTIMIZERS for r in range(runs)]
        for number, opt, seed in tqdm(jobs, desc=f"CEC-2022 D={dim}", disable=None):
            key = f"F{number}|{dim}|{budget}|{opt}|{seed}"
            if log.get(key) is None:
                fn, bounds = _problem(number, dim)
                log.add(key, {"error": minimize(fn, bounds, opt, budget, seed, progress=False).f})
        rows, ranks = [], {o: [] for o in OPTIMIZERS}
        for number in functions:
            means = {}
            cells = [f"F{number}"]
            for opt in OPTIMIZERS:
                errors = [log.get(f"F{number}|{dim}|{budget}|{opt}|{s}")["error"] for s in range(runs)]
                means[opt] = np.mean(errors)
                cells.append(f"{np.mean(errors):.3g} +- {np.std(errors):.2g}")
            order = sorted(OPTIMIZERS, key=lambda o: means[o])
            for opt in OPTIMIZERS:
                ranks[opt].append(order.index(opt) + 1)
            rows.append(cells)
        rows.append(["**mean rank**"] + [f"**{np.mean(ranks[o]):.2f}**" for o in OPTIMIZERS])
        out.append(f"### D = {dim}, {budget:,} evaluations, {runs} runs ({mode} mode)\n\n"
                   + markdown_table(["function"] + list(OPTIMIZERS), rows))
    return "\n\n".join(out)
