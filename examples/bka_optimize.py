"""Plan the paper scenario with the Black-winged Kite Algorithm and write the results.

    python examples/bka_optimize.py                         # the paper scenario
    python examples/bka_optimize.py --scenario task.yaml --budget 60000 --out results/mine

The same as ``aubo-kite optimize``; every option is in ``--help``.
"""

import sys

from aubo_env.allocator import tune_allocator
from optimizers.planning import PlanningError, plan, summary, write_outputs

if __name__ == "__main__":
    tune_allocator()  # batch scoring reuses freed memory: about 15% faster
    if len(sys.argv) > 1:  # options: hand over to the command line
        from optimizers.cli import main

        raise SystemExit(main(["optimize", *sys.argv[1:]]))
    try:
        result = plan(optimizer="bka", budget=30_030, seed=0)
    except PlanningError as error:
        raise SystemExit(f"cannot plan: {error}") from None
    print(summary(result))
    write_outputs(result, "results/paper")
