"""``aubo-kite``: the command line.  ``aubo-kite optimize`` is the main job."""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path

from aubo_env.allocator import tune_allocator

from .driver import OPTIMIZERS

DESCRIPTION = ("Collision-free, time-optimal cubic joint trajectories for the AUBO-i5. "
               "'aubo-kite optimize' is the main job: it plans a scenario and writes result.json, "
               "trajectory.csv (250 Hz) with its sidecar trajectory.json, and plots. "
               "'aubo-kite COMMAND --help' lists a command's options.")


def _version() -> str:
    try:
        from importlib.metadata import version

        return version("aubo-kite")
    except Exception:  # not installed as a distribution: the package's own
        from aubo_env import __version__

        return __version__


def _whole(minimum: int):
    """An argparse type: a whole number >= ``minimum``."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a whole number >= {minimum}, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be a whole number >= {minimum}, got {text!r}")
        return value

    parse.__name__ = f"whole number >= {minimum}"
    return parse


def _metres(text: str) -> float:
    """An argparse type: a finite length >= 0 (m)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"must be a finite number of metres >= 0, got {text!r}")
    return value


def _seconds_arg(text: str) -> float:
    """An argparse type: a finite duration > 0 (s)."""
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got {text!r}")
    return value


_seconds_arg.__name__ = "seconds"


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's default in its help, unless the help already says it (or there is none
    to say: a flag that is off, an option that is absent)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "default" in text or any(action.default is v for v in (None, False, argparse.SUPPRESS)):
            return text
        return super()._get_help_string(action)


class _Parser(argparse.ArgumentParser):
    """Errors in one line (and exit code 2), with a pointer to --help."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")


def _warning_line(message, category, filename, lineno, line=None) -> str:
    return f"aubo-kite: warning: {message}\n"


def _seconds(value) -> str:
    return "none feasible" if value is None else f"{value:.4f} s"


def _remove_checkpoints(checkpoint: Path) -> None:
    """The run's checkpoint and its branch probes' (``checkpoint.pkl.probe<i>``)."""
    for path in [checkpoint, *checkpoint.parent.glob(checkpoint.name + ".probe*")]:
        path.unlink(missing_ok=True)


def _optimize(args: argparse.Namespace) -> int:
    """The main job, and what it does to the files in ``--out``: they always belong to one run.

    Refused input (bad options or scenario, a checkpoint of another run) leaves the folder
    as it was.  A checkpoint of an unfinished run in the folder is refused without
    ``--resume`` (which continues it) or ``--fresh`` (which starts over and overwrites it at
    its own first checkpoint, so refused input still leaves it), so a crashed run
    is never lost by a rerun; ``--resume`` with no checkpoint says so on stderr and starts
    from the beginning, because a run killed before its first checkpoint (every 20
    batches) leaves none, and resuming it must still give the uninterrupted run's result.
    A run that finds no plan removes the plan files a previous run left (result.json,
    trajectory.csv, trajectory.json, the plots; nothing else) and writes a result.json that
    says it failed and why; ``--no-plots`` removes a previous run's plots."""
    from aubo_env.cycle import is_cycle

    from .pipeline import MIN_VIA_POINTS
    from .planning import PlanningError, plan, summary, write_failure, write_outputs

    if args.optimizer == "pipeline" and args.via_points is not None and args.via_points < MIN_VIA_POINTS:
        # Said here, in the option's name: the pipeline's own check names its argument.
        raise ValueError(f"--via-points {args.via_points}: the pipeline plans at least {MIN_VIA_POINTS} via "
                         "point (its detours move them); 0, the direct motion, is for the other optimizers")
    checkpoint = args.out / "checkpoint.pkl"
    unfinished = [checkpoint] * checkpoint.exists() + sorted(args.out.glob("checkpoint.pkl.probe*"))
    if unfinished and not (args.resume or args.fresh):
        raise ValueError(f"{checkpoint} holds an unfinished run: --resume continues it, --fresh starts over "
                         "(and overwrites it)")
    if args.resume and not unfinished:
        print(f"aubo-kite: note: no checkpoint to resume in {args.out} (a run leaves one only when stopped "
              "after its 20th batch): the run starts from the beginning", file=sys.stderr)
    if args.scenario is not None and is_cycle(args.scenario):
        return _optimize_cycle(args, checkpoint)
    try:
        args.out.mkdir(parents=True, exist_ok=True)
        result = plan(args.scenario, args.optimizer, args.budget, args.seed, args.via_points,
                      args.timing, args.margin, progress=not args.quiet, retime=args.retime,
                      checkpoint=checkpoint, resume=args.resume, policy=args.policy,
                      self_margin=args.self_margin, time_limit=args.time_limit)
    except PlanningError as error:  # the run finished, without a trajectory: nothing to resume
        _remove_checkpoints(checkpoint)
        command = "aubo-kite " + " ".join(getattr(args, "argv", ["optimize"]))
        removed = write_failure(args.out, str(error), {"command": command})
        gone = (f" (removed the previous run's {', '.join(removed)} from {args.out}; result.json records "
                "this failure)") if removed else ""
        print(f"aubo-kite: cannot plan this scenario: {error}{gone}", file=sys.stderr)
        return 2
    print(summary(result))
    paths = write_outputs(result, args.out, plots=not args.no_plots)
    _remove_checkpoints(checkpoint)  # the run is done: its files are written
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def _optimize_cycle(args: argparse.Namespace, checkpoint: Path) -> int:
    """The main job for a cycle file (``cycle:``): :func:`~optimizers.planning.cycle.plan_cycle`,
    ``--budget`` the episodes of the whole cycle; the same rules for the folder's files."""
    from .planning import PlanningError, write_failure
    from .planning.cycle import plan_cycle
    from .planning.cycle_outputs import cycle_summary, write_cycle_outputs

    for given, name in ((args.retime, "--retime"), (args.policy, "--policy"),
                        (args.timing != "min_feasible", "--timing optimize")):
        if given:
            raise ValueError(f"{name} plans single motions; a cycle's legs are timed by the limits")
    try:
        args.out.mkdir(parents=True, exist_ok=True)
        kwargs = {} if args.via_points is None else {"num_via_points": args.via_points}
        result = plan_cycle(args.scenario, args.optimizer, args.budget, args.seed,
                            clearance_margin=args.margin, self_margin=args.self_margin,
                            progress=not args.quiet, checkpoint=checkpoint, resume=args.resume,
                            time_limit=args.time_limit, **kwargs)
    except PlanningError as error:
        _remove_checkpoints(checkpoint)
        command = "aubo-kite " + " ".join(getattr(args, "argv", ["optimize"]))
        write_failure(args.out, str(error), {"command": command})
        print(f"aubo-kite: cannot plan this cycle: {error}", file=sys.stderr)
        return 2
    print(cycle_summary(result))
    paths = write_cycle_outputs(result, args.out, plots=not args.no_plots)
    _remove_checkpoints(checkpoint)
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def _warm_start(saved: float | None) -> str:
    """The median evaluations the warm start saved (negative: cost) to come within 5% of
    the cold run's time, in words."""
    if saved is None:
        return "the warm start: n/a (no task where both runs came within 5%)"
    if saved > 0:
        return f"the warm start saved {saved:,.0f} evaluations (median) to come within 5%"
    if saved < 0:
        return f"the warm start cost {-saved:,.0f} more evaluations (median) to come within 5%"
    return "the warm start saved no evaluations (median) to come within 5%"


def _train(args: argparse.Namespace) -> int:
    import json

    import numpy as np

    from aubo_env.files import atomic_write_text

    from . import rl

    if args.select_from is not None:
        return _train_selector(args)
    clone, env_kwargs, steps = None, None, args.steps
    if args.clone_tasks:
        from concurrent.futures import ProcessPoolExecutor

        from . import imitation

        if args.env != "AuboTrajectoryRandom-v0" or args.algo != "ppo":
            raise ValueError("--clone-tasks: behaviour cloning trains PPO on AuboTrajectoryRandom-v0 "
                             f"(got --algo {args.algo} --env {args.env})")
        args.out.mkdir(parents=True, exist_ok=True)
        pool = ProcessPoolExecutor(args.workers) if args.workers > 1 else None
        try:
            clone = imitation.expert_plans(range(args.clone_tasks), args.clone_budget,
                                           log=args.out / "expert_plans.jsonl", executor=pool,
                                           progress=not args.quiet)
        finally:
            if pool is not None:
                pool.shutdown()
        env_kwargs, steps = dict(imitation.ENV_KWARGS), 0 if steps is None else steps
        print(f"behaviour cloning on {len(clone[0])} pipeline plans of {args.clone_tasks} random tasks "
              f"({args.clone_budget:,} episodes each)")
    result = rl.train(args.algo, args.env, steps, args.seed, args.out, progress=not args.quiet,
                      hyperparams=args.hyperparams, env_kwargs=env_kwargs, clone=clone)
    print(f"trained {args.algo} on {args.env}: {result.steps} steps in {result.seconds:.0f} s "
          f"({result.steps / max(result.seconds, 1e-9):.0f} steps/s); saved {result.model_path}")
    best = None if not np.isfinite(result.best_time_s) else float(result.best_time_s)
    print(f"best feasible trajectory among the training episodes: {_seconds(best)}")
    record = {"algo": args.algo, "env": args.env, "steps": result.steps, "seed": args.seed,
              "seconds": result.seconds, "best_training_time_s": best,
              "command": "aubo-kite " + " ".join(args.argv)}
    if args.env == "AuboTrajectoryRandom-v0" and args.eval_tasks and clone is not None:
        model = rl.load(result.model_path)
        seeds = range(100_000, 100_000 + args.eval_tasks)  # never drawn in training
        rows = rl.evaluate_policy(model, seeds)
        feasible = [r["duration_s"] for r in rows if r["feasible"]]
        report = {"tasks": len(rows), "policy_feasible_rate": len(feasible) / len(rows),
                  "policy_median_s": rl._median(feasible),
                  "fixed_zero_action": rl.fixed_action_report(seeds, np.zeros(model.action_space.shape),
                                                              model),
                  "rows": [{k: v for k, v in r.items() if k != "action"} for r in rows]}
        record["held_out"] = report
        print(f"held-out tasks ({report['tasks']}): policy feasible {report['policy_feasible_rate']:.0%}, "
              f"median {_seconds(report['policy_median_s'])}; the all-zero action (the base motion) "
              f"feasible {report['fixed_zero_action']['feasible_rate']:.0%}")
    elif args.env == "AuboTrajectoryRandom-v0" and args.eval_tasks:
        model = rl.load(result.model_path)
        seeds = range(100_000, 100_000 + args.eval_tasks)  # never drawn in training
        report = rl.held_out_report(model, seeds, args.bka_budget, progress=not args.quiet)
        record["held_out"] = report
        print(f"held-out tasks ({report['tasks']}): policy feasible {report['policy_feasible_rate']:.0%}, "
              f"median {_seconds(report['policy_median_s'])}; BKA median {_seconds(report['bka_median_s'])}; "
              f"one fixed action feasible {report['fixed_mean_policy_action']['feasible_rate']:.0%}; "
              f"{_warm_start(report['median_evals_saved'])}")
    atomic_write_text(args.out / "evaluation.json", json.dumps(record, indent=2, default=float) + "\n")
    # RL Zoo's record of a run: the hyperparameters used and how the model was made.
    import yaml

    config = {args.env: rl.load_hyperparams(args.algo, args.env, args.hyperparams),
              "run": {"command": record["command"], "algo": args.algo, "seed": args.seed,
                      "steps": result.steps, "wall_s": round(result.seconds, 1),
                      "env_kwargs": env_kwargs or {}}}
    if clone is not None:
        config["run"]["behaviour_cloning"] = {
            "expert": f"the default pipeline, {args.clone_budget} episodes a task, seed 0",
            "tasks": f"random_scenario seeds 0-{args.clone_tasks - 1}", "pairs": int(len(clone[0])),
            "data": "expert_plans.jsonl"}
    atomic_write_text(args.out / "config.yml", yaml.safe_dump(config, sort_keys=False))
    return 0


def _train_selector(args: argparse.Namespace) -> int:
    import json

    import yaml

    from aubo_env.files import atomic_write_text

    from . import rl, selector

    done = selector.train_from_library(args.select_from, args.score_tasks, args.out, args.workers, args.seed,
                                       progress=not args.quiet)
    print(f"a plan selector over {done['plans']} stored plans, fitted on {done['tasks']:,} scored tasks "
          f"({done['score_s']:.0f} s scoring, {done['fit_s']:.0f} s fitting); "
          f"saved {done['model']}")
    record = {"command": "aubo-kite " + " ".join(args.argv), "seed": args.seed,
              **{k: (str(v) if k == "model" else v) for k, v in done.items()}}
    policy = rl.load_policy(done["model"])
    if args.eval_tasks:
        rows = rl.evaluate_policy(policy, range(100_000, 100_000 + args.eval_tasks))
        feasible = [r["duration_s"] for r in rows if r["feasible"]]
        record["held_out"] = {"tasks": len(rows), "policy_feasible_rate": len(feasible) / len(rows),
                              "policy_median_s": rl._median(feasible)}
        print(f"held-out tasks ({len(rows)}): one forward pass feasible {len(feasible) / len(rows):.0%}, "
              f"median {_seconds(rl._median(feasible))}")
    atomic_write_text(args.out / "evaluation.json", json.dumps(record, indent=2, default=float) + "\n")
    env_id = selector.random_env_id(done["cells"])
    tasks = "random_scenario(seed, 6, cell=True)" if done["cells"] else "random_scenario"
    config = {env_id: {"policy": "MlpPolicy", "policy_kwargs": {
                  "net_arch": {"pi": list(selector.NET_ARCH), "vf": [64]},
                  "features_extractor_class": "optimizers.task_features.TaskFeatures"},
                  "fit": "binary cross-entropy of the logits on which stored plans are feasible",
                  "epochs": selector.EPOCHS, "batch_size": 256, "learning_rate": 1e-3},
              "run": {"command": record["command"], "seed": args.seed, "steps": 0,
                      "wall_s": round(done["score_s"] + done["fit_s"], 1),
                      "env_kwargs": policy.aubo_env_kwargs,
                      "plan_selector": {"plans": f"{args.select_from} ({done['plans']} stored plans)",
                                        "tasks": f"{tasks} seeds 0-{done['tasks'] - 1}",
                                        "scores": "scores/ (not kept in git: the command makes them)"}}}
    atomic_write_text(args.out / "config.yml", yaml.safe_dump(config, sort_keys=False))
    return 0


def _compare(args: argparse.Namespace) -> int:
    from . import compare

    every = compare.OPTIMIZER_METHODS + compare.RL_METHODS + compare.POLICY_METHODS
    default = compare.OPTIMIZER_METHODS + compare.RL_METHODS
    methods = tuple(m for m in args.methods.split(",") if m) if args.methods else default
    unknown = set(methods) - set(every)
    if unknown or not methods:
        raise ValueError(f"--methods: unknown methods {sorted(unknown)}; choose from {', '.join(every)}"
                         if unknown else f"--methods: name at least one of {', '.join(every)}")
    result = compare.run(args.out, args.budget, args.seeds, args.rl_seeds, args.rl_tasks, args.tasks,
                         methods, progress=not args.quiet, scenarios=args.scenario or [], policy=args.policy)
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


#: The envs and algorithms ``train`` trains, the first of each its default.
TRAIN_ENVS = ("AuboTrajectory-v0", "AuboTrajectoryRandom-v0", "AuboTrajectoryRandomCell-v0")
TRAIN_ALGORITHMS = ("ppo", "sac", "td3")


def _shipped_steps() -> str:
    """The shipped hyperparameter files' n_timesteps per env and algorithm, for the help."""
    from .rl import load_hyperparams

    described: dict[str, list[str]] = {}
    for env in TRAIN_ENVS:
        by_count: dict[int, list[str]] = {}
        for algo in TRAIN_ALGORITHMS:
            by_count.setdefault(int(load_hyperparams(algo, env)["n_timesteps"]), []).append(algo)
        text = (f"{next(iter(by_count)):,}" if len(by_count) == 1 else
                ", ".join(f"{' and '.join(algos)} {count:,}" for count, algos in by_count.items()))
        described.setdefault(text, []).append(env)
    return "; ".join(f"{' and '.join(envs)}: {text}" for text, envs in described.items())


def build_parser() -> argparse.ArgumentParser:
    from .compare import SUITE

    fmt = {"formatter_class": _HelpFormatter}
    parser = _Parser(prog="aubo-kite", description=DESCRIPTION, **fmt)
    parser.add_argument("--version", action="version", version=f"aubo-kite {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    opt = sub.add_parser("optimize", help="plan a trajectory (the BKA-based pipeline or a peer), write "
                         "the results",
                         description="Plan a collision-free, time-optimal trajectory for a scenario and "
                         "write result.json, trajectory.csv, trajectory.json and the plots into --out. "
                         "Exit code 2, with a message, when the input is bad or nothing feasible is found.",
                         **fmt)
    opt.add_argument("--scenario", type=Path, default=None,
                     help="scenario file (JSON or YAML; see README); default: the paper scenario. A file "
                     "with cycle: (a list of stop and pass points) plans the whole cycle as one motion")
    opt.add_argument("--optimizer", default="pipeline", choices=["pipeline", *sorted(OPTIMIZERS)],
                     help="pipeline: BKA, then a CMA-ES refinement, then an SLSQP polish, on a "
                     "6-via-point spline; or one optimiser alone on a 2-via-point spline")
    opt.add_argument("--budget", type=_whole(1), default=None,
                     help="episode evaluations, the branch probes of pose ends included (default: 3,030 "
                     "for the pipeline, whose last stage is a gradient polish; 30,030 for one optimiser "
                     "alone, the seed's pop 30 x (1 + 2 x 500 iterations); 10,010 a leg for a cycle)")
    opt.add_argument("--time-limit", type=_seconds_arg, default=None, metavar="S",
                     help="stop the search S seconds in, with the best strict plan found so far (the "
                     "re-check and the files follow; the summary says so)")
    opt.add_argument("--seed", type=_whole(0), default=0, help="random seed: same seed, same result")
    opt.add_argument("--via-points", type=_whole(0), default=None,
                     help="via points of the spline (default: 6 for the pipeline, 2 for the others)")
    opt.add_argument("--timing", default="min_feasible", choices=("min_feasible", "optimize"),
                     help="min_feasible: the least time within the limits for each path shape; optimize: "
                     "segment times from the optimiser, limit violations penalised")
    opt.add_argument("--margin", type=_metres, default=None,
                     help="clearance (m) the arm and its tool keep from obstacles and the floor (default: "
                     "0.001 for the pipeline, 0 for the others)")
    opt.add_argument("--self-margin", type=_metres, default=None,
                     help="clearance (m) the arm's own links and its tool keep from each other (default: 0, "
                     "they need only stay apart)")
    opt.add_argument("--retime", choices=("toppra",), default=None,
                     help="also re-time the best path with TOPP-RA (needs toppra; time-optimal on its grid "
                     "of path points, stretched to keep the limits between them); the files hold the faster "
                     "of the re-timing (no longer cubic) and the cubic, and say which")
    opt.add_argument("--policy", type=Path, default=None, metavar="PATH.zip|PATH.jsonl",
                     help="a trained policy (aubo-kite train; needs the rl extra), or a plan library (the "
                     ".jsonl of stored plans, e.g. models/ppo_cloned/expert_plans.jsonl): its action "
                     "warm-starts the pipeline (polished first when within 1.5x the bang-bang bound) or "
                     "BKA, or is evaluated beside the other optimisers; the faster feasible trajectory is "
                     "the plan")
    opt.add_argument("--out", type=Path, default=Path("results"), help="output folder")
    start = opt.add_mutually_exclusive_group()
    start.add_argument("--resume", action="store_true",
                       help="continue the same run from OUT/checkpoint.pkl (written every 20 batches, "
                       "removed when the run finishes) after a crash; without one, say so and start from "
                       "the beginning")
    start.add_argument("--fresh", action="store_true",
                       help="start over in a folder holding an unfinished run's OUT/checkpoint.pkl, "
                       "overwriting it (without --resume or --fresh such a checkpoint is refused)")
    opt.add_argument("--no-plots", action="store_true",
                     help="skip the PNG plots (and remove those a previous run left in OUT)")
    opt.add_argument("--quiet", action="store_true", help="no progress bar")
    opt.set_defaults(run=_optimize)

    train = sub.add_parser("train", help="train the Stable-Baselines3 baseline (needs the rl extra)",
                           description="Train PPO, SAC or TD3 on an AuboTrajectory env and save the model "
                           "as OUT/<algo>_<env>.zip; needs the rl extra.", **fmt)
    # PPO by default: on two cores it runs about five times as many steps a second as SAC
    # (README), and the kept random-task policy is PPO's.
    train.add_argument("--algo", default=TRAIN_ALGORITHMS[0], choices=TRAIN_ALGORITHMS, help="the algorithm")
    train.add_argument("--env", default=TRAIN_ENVS[0], choices=TRAIN_ENVS,
                       help="the paper task, a new random task of spheres, or a new random work cell "
                            "each episode")
    train.add_argument("--steps", type=_whole(1), default=None,
                       help="training steps (default: the hyperparameter file's n_timesteps; "
                            f"{_shipped_steps()})")
    train.add_argument("--seed", type=_whole(0), default=0, help="random seed")
    train.add_argument("--hyperparams", type=Path, default=None,
                       help="a zoo-style YAML file (default: optimizers/hyperparams/<algo>.yml)")
    train.add_argument("--out", type=Path, default=Path("results/rl"), help="output folder")
    train.add_argument("--eval-tasks", type=_whole(0), default=30,
                       help="held-out random tasks to evaluate a random-scenario policy on (0: none)")
    train.add_argument("--bka-budget", type=_whole(1), default=30_030,
                       help="BKA's budget on each held-out task")
    train.add_argument("--clone-tasks", type=_whole(0), default=0,
                       help="behaviour-clone PPO on the default pipeline's plans of this many random tasks "
                            "(seeds 0..N-1) first, in the pipeline's modes action space; --steps then "
                            "defaults to 0 (the cloned policy as it is). 0: no cloning")
    train.add_argument("--clone-budget", type=_whole(1), default=6_030,
                       help="the pipeline's episodes per expert plan")
    train.add_argument("--select-from", type=Path, default=None, metavar="PLANS.jsonl",
                       help="train a plan selector instead (PPO's categorical policy over a plan library's "
                            "stored plans, fitted to which are feasible on --score-tasks random tasks; "
                            "optimizers/selector.py); --algo, --env, --steps and the cloning options "
                            "do not apply")
    train.add_argument("--score-tasks", type=_whole(1), default=16_000,
                       help="with --select-from: the random tasks (seeds 0..N-1) to score the stored "
                            "plans on")
    train.add_argument("--workers", type=_whole(1), default=1,
                       help="processes planning the expert tasks (or scoring the stored plans) in parallel")
    train.add_argument("--quiet", action="store_true", help="no progress bars")
    train.set_defaults(run=_train)

    cmp = sub.add_parser("compare", help="every method on equal terms, resumable",
                         description="Every method on the paper task and a fixed suite of random tasks, "
                         "the same budget for all; resumes from OUT/runs.jsonl.", **fmt)
    cmp.add_argument("--budget", type=_whole(1), default=30_000, help="episodes per run, for everyone")
    cmp.add_argument("--seeds", type=_whole(1), default=5, help="seeds per optimiser and task")
    cmp.add_argument("--rl-seeds", type=_whole(0), default=2, help="seeds per RL method (minutes a run)")
    cmp.add_argument("--rl-tasks", type=_whole(0), default=1, help="how many tasks RL runs on (paper first)")
    cmp.add_argument("--tasks", type=_whole(0), default=None,
                     help=f"how many suite tasks beside the paper's (default: all {len(SUITE)} of them)")
    cmp.add_argument("--methods", default=None,
                     help="comma-separated methods (default: every optimiser and RL method; policy, the "
                          "policy's one forward pass, and policy-warm, the pipeline warm-started from it, "
                          "are added by name)")
    cmp.add_argument("--policy", type=Path, default=None, metavar="ZIP",
                     help="the policy rows' policy: a Stable-Baselines3 zip or a plan library's .jsonl "
                          "(default: models/plan_selector/ppo_selector.zip)")
    cmp.add_argument("--scenario", type=Path, action="append", default=None, metavar="FILE",
                     help="a task of your own after the suite's, under its name (the file's name key, "
                          "else its stem; repeatable)")
    cmp.add_argument("--out", type=Path, default=Path("results/compare"), help="output folder")
    cmp.add_argument("--quiet", action="store_true", help="no progress bar")
    cmp.set_defaults(run=_compare)

    sweep = sub.add_parser("sweep", help="run a grid of scenarios x optimisers x seeds on Dask",
                           description="Run a grid of scenarios x optimisers x seeds on a Dask cluster "
                           "(the sweep extra) or, with --sequential, in this process. The grid is a YAML "
                           "file with the keys scenarios (a list; each one of: paper, the paper task; "
                           "random:N, N random tasks of spheres, seeds 0..N-1; cell:N, N random work "
                           "cells; or a scenario file, relative to the grid file), optimizers (a list of "
                           f"{', '.join(['pipeline', *sorted(OPTIMIZERS)])}), seeds (a list of whole "
                           "numbers), "
                           "budget (episodes a job, default 30,030) and, optional, num_via_points, timing "
                           "and clearance_margin (m), as optimize's --via-points, --timing and --margin.",
                           **fmt)
    sweep.add_argument("grid", type=Path, help="the sweep's YAML file (see above)")
    sweep.add_argument("--results", type=Path, default=Path("results/sweep.jsonl"),
                       help="JSON-lines results; a sweep over an existing file runs only what is missing")
    sweep.add_argument("--address", default=None, help="a Dask scheduler address (default: a LocalCluster)")
    sweep.add_argument("--workers", type=_whole(1), default=2, help="LocalCluster worker processes")
    sweep.add_argument("--sequential", action="store_true", help="no Dask: run every job in this process")
    sweep.add_argument("--quiet", action="store_true", help="no progress bar")
    sweep.set_defaults(run=_sweep)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(argv)
    args.argv = argv
    tune_allocator()
    formatwarning, warnings.formatwarning = warnings.formatwarning, _warning_line
    try:
        return args.run(args)
    except (ValueError, OSError, ImportError) as error:  # bad input, a missing file or extra
        print(f"aubo-kite: {error}", file=sys.stderr)
        return 2
    finally:
        warnings.formatwarning = formatwarning


if __name__ == "__main__":
    raise SystemExit(main())
