"""What the command line accepts: ``aubo-kite``'s parser, each option with its unit and
default (the command-line reference is generated from it)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from optimizers.search.driver import OPTIMIZERS

__all__ = ["DESCRIPTION", "TRAIN_ALGORITHMS", "TRAIN_ENVS", "build_parser"]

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


def _positive(unit: str, name: str):
    """An argparse type: a finite number > 0 of ``unit`` (shown as ``name`` in its errors)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and value > 0):
            raise argparse.ArgumentTypeError(f"must be a positive number of {unit}, got {text!r}")
        return value

    parse.__name__ = name
    return parse


_seconds_arg = _positive("seconds", "seconds")
_hertz = _positive("Hz", "Hz")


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


TRAIN_ENVS = ("AuboTrajectory-v0", "AuboTrajectoryRandom-v0", "AuboTrajectoryRandomCell-v0", "AuboCycle-v0")
TRAIN_ALGORITHMS = ("ppo", "sac", "td3")


def _shipped_steps() -> str:
    """The shipped hyperparameter files' n_timesteps per env and algorithm, for the help."""
    from optimizers.learn.rl import load_hyperparams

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
    from optimizers.app.compare import SUITE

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
    opt.add_argument("--fast", action="store_true",
                     help="the fast path: the nearest stored plans of models/ (sphere tasks, cells) scored "
                     "on the task, the fastest polished; when that certifies a faster plan it is the plan "
                     "(result.json source 'fast path'), else the full pipeline runs (optimizers.learn.fast)")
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
                     help="skip the PNG plots and view.html (and remove those a previous run left in OUT)")
    opt.add_argument("--quiet", action="store_true", help="no progress bar")

    train = sub.add_parser("train", help="train the Stable-Baselines3 baseline (needs the rl extra)",
                           description="Train PPO, SAC or TD3 on an aubo_env env and save the model "
                           "as OUT/<algo>_<env>.zip; needs the rl extra.", **fmt)
    # PPO by default: on two cores it runs about five times as many steps a second as SAC
    # (README), and the kept random-task policy is PPO's.
    train.add_argument("--algo", default=TRAIN_ALGORITHMS[0], choices=TRAIN_ALGORITHMS, help="the algorithm")
    train.add_argument("--env", default=TRAIN_ENVS[0], choices=TRAIN_ENVS,
                       help="the paper task, a new random task of spheres or a new random work cell "
                            "each episode, or a whole cycle (the paper task as a closed cycle)")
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
                            "optimizers/learn/selector.py); --algo, --env, --steps and the cloning options "
                            "do not apply")
    train.add_argument("--score-tasks", type=_whole(1), default=16_000,
                       help="with --select-from: the random tasks (seeds 0..N-1) to score the stored "
                            "plans on")
    train.add_argument("--workers", type=_whole(1), default=1,
                       help="processes planning the expert tasks (or scoring the stored plans) in parallel")
    train.add_argument("--quiet", action="store_true", help="no progress bars")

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

    view = sub.add_parser("view", help="the plan in 3D in a browser: write RESULT_DIR/view.html and open it",
                          description="Write view.html, one self-contained page that plays the plan in "
                          "RESULT_DIR (a single motion or a cycle, as aubo-kite optimize wrote it) in 3D, "
                          "offline, and open it in the browser. The page opens paused at #t=SECONDS after "
                          "its name (e.g. view.html#t=0.35).", **fmt)
    view.add_argument("result_dir", type=Path, metavar="RESULT_DIR", help="a folder aubo-kite optimize wrote")
    view.add_argument("--out", type=Path, default=None, help="the page (default: RESULT_DIR/view.html)")
    view.add_argument("--no-open", action="store_true", help="only write the page")

    from optimizers.export.export import FORMATS

    exp = sub.add_parser("export", help="write a plan for AUBO's controller: a ROS 2 goal, a rosbag2, "
                         "AUBO's offline trajectory file or the CSV at any rate",
                         description="Read a folder aubo-kite optimize wrote (a single motion or a cycle), "
                         "rebuild its exact spline and write it in AUBO's joint convention and names, after "
                         "checking it against the position limits AUBO's driver enforces (+-3.04 rad); "
                         "metadata (source, frames, limits) goes to OUT.json. Exit code 2, with a message, "
                         "for a bad request or a plan the driver would refuse.", **fmt)
    exp.add_argument("result_dir", type=Path, metavar="RESULT_DIR", help="a folder of aubo-kite optimize")
    exp.add_argument("--format", required=True, choices=FORMATS,
                     help="ros2: a FollowJointTrajectory goal (YAML for ros2 action send_goal), points "
                     "at the spline's knots; rosbag2: a bag of that trajectory and /joint_states (needs "
                     "the export extra); aubo: AUBO's offline trajectory file (.offt, a line every 5 ms; "
                     "examples/play_on_aubo.py plays it); csv: trajectory.csv's columns at --rate")
    exp.add_argument("--out", type=Path, default=None,
                     help="the file (a folder for rosbag2) to write (default: in RESULT_DIR, "
                     "follow_joint_trajectory.yaml, rosbag2, trajectory.offt or trajectory_<rate>hz.csv)")
    exp.add_argument("--rate", type=_hertz, default=None, metavar="HZ",
                     help="the sampling rate of rosbag2's /joint_states and of csv (default 250, the CSV's) "
                     "and of aubo (default 200: AUBO's 5 ms); not for ros2")
    exp.add_argument("--cubic", action="store_true",
                     help="for a plan re-timed with TOPP-RA (refused: no cubic), export the cubic spline it "
                     "re-timed instead")
    return parser
