"""``aubo-kite``: the command line.  ``aubo-kite optimize`` is the main job."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .driver import OPTIMIZERS


def _optimize(args: argparse.Namespace) -> int:
    from .planning import PlanningError, plan, summary, write_outputs

    try:
        args.out.mkdir(parents=True, exist_ok=True)
        result = plan(args.scenario, args.optimizer, args.budget, args.seed, args.via_points,
                      args.timing, args.margin, progress=not args.quiet, retime=args.retime,
                      checkpoint=args.out / "checkpoint.pkl", resume=args.resume)
    except PlanningError as error:
        print(f"aubo-kite: cannot plan this scenario: {error}", file=sys.stderr)
        return 2
    print(summary(result))
    paths = write_outputs(result, args.out, plots=not args.no_plots)
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def _sweep(args: argparse.Namespace) -> int:
    from .sweep import load_grid, run_sweep

    grid = load_grid(args.grid)
    rows = run_sweep(grid, args.results, address=args.address, workers=args.workers,
                     sequential=args.sequential, progress=not args.quiet)
    feasible = sum(r["feasible"] for r in rows)
    print(f"{len(rows)} jobs, {feasible} feasible; results in {args.results}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="aubo-kite", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    opt = sub.add_parser("optimize", help="plan a trajectory with BKA (or a peer) and write the results")
    opt.add_argument("--scenario", type=Path, default=None,
                     help="scenario file (JSON or YAML); the paper scenario when absent")
    opt.add_argument("--optimizer", default="bka", choices=sorted(OPTIMIZERS))
    opt.add_argument("--budget", type=int, default=30_030,
                     help="episode evaluations (default: the seed's pop 30 x (1 + 2 x 500 iterations))")
    opt.add_argument("--seed", type=int, default=0)
    opt.add_argument("--via-points", type=int, default=2)
    opt.add_argument("--timing", default="min_feasible", choices=("min_feasible", "optimize"))
    opt.add_argument("--margin", type=float, default=0.0, help="clearance margin (m)")
    opt.add_argument("--retime", choices=("toppra",), default=None,
                     help="re-time the best path time-optimally with TOPP-RA (no longer cubic)")
    opt.add_argument("--out", type=Path, default=Path("results"))
    opt.add_argument("--resume", action="store_true",
                     help="continue from OUT/checkpoint.pkl (written every 20 batches) after a crash")
    opt.add_argument("--no-plots", action="store_true")
    opt.add_argument("--quiet", action="store_true", help="no progress bar")
    opt.set_defaults(run=_optimize)
    sweep = sub.add_parser("sweep", help="run a grid of scenarios x optimisers x seeds on Dask")
    sweep.add_argument("grid", type=Path, help="the sweep's YAML file")
    sweep.add_argument("--results", type=Path, default=Path("results/sweep.jsonl"),
                       help="JSON-lines results; a sweep over an existing file runs only what is missing")
    sweep.add_argument("--address", default=None, help="a Dask scheduler address (default: a LocalCluster)")
    sweep.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes")
    sweep.add_argument("--sequential", action="store_true", help="no Dask: run in this process")
    sweep.add_argument("--quiet", action="store_true")
    sweep.set_defaults(run=_sweep)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except (ValueError, FileNotFoundError) as error:
        print(f"aubo-kite: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
