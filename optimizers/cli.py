"""``aubo-kite``: the command line.  ``aubo-kite optimize`` is the main job."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from aubo_env.allocator import tune_allocator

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


def _train(args: argparse.Namespace) -> int:
    import json

    import numpy as np

    from aubo_env.files import atomic_write_text

    from . import rl

    result = rl.train(args.algo, args.env, args.steps, args.seed, args.out, progress=not args.quiet,
                      hyperparams=args.hyperparams)
    print(f"trained {args.algo} on {args.env}: {result.steps} steps in {result.seconds:.0f} s "
          f"({result.steps / result.seconds:.0f} steps/s); saved {result.model_path}")
    best = "none feasible" if not np.isfinite(result.best_time_s) else f"{result.best_time_s:.4f} s"
    print(f"best feasible trajectory among the training episodes: {best}")
    record = {"algo": args.algo, "env": args.env, "steps": result.steps, "seed": args.seed,
              "seconds": result.seconds, "best_training_time_s": result.best_time_s
              if np.isfinite(result.best_time_s) else None, "command": "aubo-kite " + " ".join(args.argv)}
    if args.env == "AuboTrajectoryRandom-v0" and args.eval_tasks:
        model = rl.load(result.model_path)
        seeds = range(100_000, 100_000 + args.eval_tasks)  # never drawn in training
        report = rl.policy_report(model, seeds, args.bka_budget, progress=not args.quiet)
        actions = np.array([r["action"] for r in rl.evaluate_policy(model, seeds)])
        report["fixed_zero_action"] = rl.fixed_action_report(seeds, np.zeros(actions.shape[1]))
        report["fixed_mean_policy_action"] = rl.fixed_action_report(seeds, actions.mean(axis=0))
        record["held_out"] = report
        print(f"held-out tasks: policy feasible {report['policy_feasible_rate']:.0%}, median "
              f"{report['policy_median_s']} s; BKA median {report['bka_median_s']} s; one fixed action "
              f"feasible {report['fixed_mean_policy_action']['feasible_rate']:.0%}; warm start saves "
              f"{report['median_evals_saved']} evaluations (median)")
    atomic_write_text(args.out / "evaluation.json", json.dumps(record, indent=2, default=float) + "\n")
    return 0


def _compare(args: argparse.Namespace) -> int:
    from . import compare

    every = compare.OPTIMIZER_METHODS + compare.RL_METHODS
    methods = tuple(args.methods.split(",")) if args.methods else every
    unknown = set(methods) - set(every)
    if unknown:
        raise ValueError(f"unknown methods {sorted(unknown)}")
    result = compare.run(args.out, args.budget, args.seeds, args.rl_seeds, args.rl_tasks, args.tasks,
                         methods, progress=not args.quiet)
    print(compare.table(result["summary"], args.budget))
    print(f"wrote {args.out}/table.md, compare.json, convergence.png")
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
    train = sub.add_parser("train", help="train the Stable-Baselines3 baseline (needs the rl extra)")
    train.add_argument("--algo", default="sac", choices=("sac", "ppo", "td3"))
    train.add_argument("--env", default="AuboTrajectory-v0",
                       choices=("AuboTrajectory-v0", "AuboTrajectoryRandom-v0"))
    train.add_argument("--steps", type=int, default=None, help="default: the hyperparameter file's")
    train.add_argument("--seed", type=int, default=0)
    train.add_argument("--hyperparams", type=Path, default=None, help="a zoo-style YAML file")
    train.add_argument("--out", type=Path, default=Path("results/rl"))
    train.add_argument("--eval-tasks", type=int, default=30,
                       help="held-out random tasks to evaluate a random-scenario policy on")
    train.add_argument("--bka-budget", type=int, default=30_030, help="BKA's budget on each held-out task")
    train.add_argument("--quiet", action="store_true")
    train.set_defaults(run=_train)
    cmp = sub.add_parser("compare", help="every method on equal terms, resumable")
    cmp.add_argument("--budget", type=int, default=30_000, help="episodes per run, for everyone")
    cmp.add_argument("--seeds", type=int, default=5)
    cmp.add_argument("--rl-seeds", type=int, default=2, help="RL costs minutes a run: fewer seeds")
    cmp.add_argument("--rl-tasks", type=int, default=1, help="how many tasks RL runs on (paper first)")
    cmp.add_argument("--tasks", type=int, default=None, help="how many suite tasks beside the paper's")
    cmp.add_argument("--methods", default=None, help="comma-separated subset")
    cmp.add_argument("--out", type=Path, default=Path("results/compare"))
    cmp.add_argument("--quiet", action="store_true")
    cmp.set_defaults(run=_compare)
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
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    args.argv = argv
    tune_allocator()
    try:
        return args.run(args)
    except (ValueError, FileNotFoundError, ImportError) as error:  # bad input, a missing extra
        print(f"aubo-kite: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
