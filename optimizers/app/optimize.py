"""``aubo-kite optimize``: plan a scenario or a cycle and write its files, keeping the
folder's files to one run."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def _remove_checkpoints(checkpoint: Path) -> None:
    """The run's checkpoint and its branch probes' (``checkpoint.pkl.probe<i>``)."""
    for path in [checkpoint, *checkpoint.parent.glob(checkpoint.name + ".probe*")]:
        path.unlink(missing_ok=True)


def _check_out(out: Path) -> None:
    """``--out`` must be a folder, or a path one can be made at."""
    for folder in (out, *out.parents):
        if folder.exists():
            if not folder.is_dir():
                raise ValueError(f"--out {out} is a file, not a folder" if folder == out else
                                 f"--out {out}: {folder} is a file, so no folder can be made in it")
            return


def _out_folder(out: Path) -> None:
    """Make ``--out``; a failure names it."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ValueError(f"--out {out}: cannot make the folder ({error.strerror or error})") from None


def _write(write, plan, args: argparse.Namespace, checkpoint: Path) -> int:
    """Write the plan's files; a write that fails leaves the folder as a failed run (its plan
    files removed, a result.json saying why, no checkpoint) and exits 2."""
    from optimizers.report.outputs import write_failure

    try:
        paths = write(plan, args.out, plots=not args.no_plots)
    except (OSError, ValueError, MemoryError) as error:
        _remove_checkpoints(checkpoint)  # the search is done: a rerun must not be refused for it
        why = f"writing the files failed: {error or type(error).__name__}"
        command = "aubo-kite " + " ".join(getattr(args, "argv", ["optimize"]))
        write_failure(args.out, why, {"command": command})
        print(f"aubo-kite: {why} (result.json in {args.out} records this failure)", file=sys.stderr)
        return 2
    _remove_checkpoints(checkpoint)  # the run is done: its files are written
    print("wrote " + ", ".join(str(p) for p in paths))
    return 0


def _loaded_policy(path: Path | None):
    """``--policy``'s policy, loaded
    ([`optimizers.learn.policies.load_policy`][optimizers.learn.policies.load_policy])."""
    if path is None:
        return None
    from optimizers.learn.policies import load_policy

    return load_policy(path)


def optimize_command(args: argparse.Namespace) -> int:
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
    says it failed and why, and so does a run whose files cannot be written (its checkpoint
    removed too, so that the next run is not refused for it); ``--no-plots`` removes a
    previous run's plots.  ``--out`` naming a file is refused by name."""
    from aubo_env.cycle.cycle import is_cycle
    from optimizers.planning.pipeline import MIN_VIA_POINTS
    from optimizers.planning.planner import PlanningError, plan
    from optimizers.report.outputs import write_failure, write_outputs
    from optimizers.report.summary import summary

    _check_out(args.out)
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
    fast = getattr(args, "fast", False)
    if fast and (args.optimizer != "pipeline" or args.policy is not None):
        raise ValueError("--fast plans with the default pipeline and a stored plan: drop "
                         + ("--optimizer" if args.optimizer != "pipeline" else "--policy"))
    _out_folder(args.out)
    try:
        common = {"num_via_points": args.via_points, "timing": args.timing, "clearance_margin": args.margin,
                  "progress": not args.quiet, "retime": args.retime, "checkpoint": checkpoint,
                  "resume": args.resume, "self_margin": args.self_margin, "time_limit": args.time_limit}
        if fast:
            from optimizers.learn.fast import plan_fast

            result = plan_fast(args.scenario, args.budget, args.seed, **common)
        else:
            result = plan(args.scenario, args.optimizer, args.budget, args.seed,
                          policy=_loaded_policy(args.policy), **common)
    except PlanningError as error:  # the run finished, without a trajectory: nothing to resume
        _remove_checkpoints(checkpoint)
        command = "aubo-kite " + " ".join(getattr(args, "argv", ["optimize"]))
        removed = write_failure(args.out, str(error), {"command": command})
        gone = (f" (removed the previous run's {', '.join(removed)} from {args.out}; result.json records "
                "this failure)") if removed else ""
        print(f"aubo-kite: cannot plan this scenario: {error}{gone}", file=sys.stderr)
        return 2
    print(summary(result))
    return _write(write_outputs, result, args, checkpoint)


def _optimize_cycle(args: argparse.Namespace, checkpoint: Path) -> int:
    """The main job for a cycle file (``cycle:``):
    [`plan_cycle`][optimizers.planning.cycle_planner.plan_cycle],
    ``--budget`` the episodes of the whole cycle; the same rules for the folder's files."""
    from aubo_env.cycle.cycle import as_cycle
    from optimizers.planning.cycle_planner import plan_cycle
    from optimizers.planning.planner import PlanningError
    from optimizers.report.cycle_outputs import csv_refusal, cycle_summary, write_cycle_outputs
    from optimizers.report.outputs import write_failure

    for given, name in ((args.retime, "--retime"), (args.timing != "min_feasible", "--timing optimize")):
        if given:
            raise ValueError(f"{name} plans single motions; a cycle's legs are timed by the limits")
    if getattr(args, "fast", False):
        raise ValueError("--fast plans single motions from stored plans; a cycle's legs have none: plan the "
                         "cycle without it")
    if args.policy is not None:
        raise ValueError("--policy warm-starts single motions: its policy or plan library proposes one "
                         "motion's action, not a cycle's legs; plan the cycle without it")
    cycle = as_cycle(args.scenario)
    refusal = csv_refusal(cycle, cycle.dwell_s + sum(cycle.bounds()), at_least=True)
    if refusal:  # said now, not after the search
        raise ValueError(refusal)
    _out_folder(args.out)
    try:
        kwargs = {} if args.via_points is None else {"num_via_points": args.via_points}
        result = plan_cycle(cycle, args.optimizer, args.budget, args.seed,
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
    return _write(write_cycle_outputs, result, args, checkpoint)
