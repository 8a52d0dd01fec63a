"""`trantac demo`: collect 40 demonstrations on the 40 mm prism, train the tactile policy
(cpu preset), run Experiment 2 with the touch controls, and print the paper's table beside
ours; results.json (with the largest contact force) goes under --out.

    trantac demo --out runs/demo            # the full job (at most ~30 min on 2 cores)
    trantac demo --quick --out runs/quick   # a few minutes: the chain end to end

    trantac demo --experiment 1 --out runs/exp1          # Experiment 1: four tasks, Table II
    trantac demo --experiment 1 --task usb --quick --out runs/exp1_quick

Experiment 1 collects demonstrations with images per task, trains the three variants
(vision + TranTac, vision only, vision + F/T), evaluates each (the TranTac policy also with
its IMU zeroed, every row with an aid also without it) and prints Table II beside the paper's.

Re-running the same command resumes (collected episodes, finished training and finished
evaluations are kept).
"""

from __future__ import annotations

import argparse

from trantac.demonstrators.touch_search import SEARCH_PATTERNS
from trantac.errors import UserError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="the whole pipeline: collect, train, evaluate, compare with the paper",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default="runs/demo", help="output directory (default runs/demo)")
    p.add_argument("--experiment", type=int, choices=[1, 2], default=2, help="1: Table II's four grasp-and-"
                   "insert tasks; 2: Table III's tactile-only insertion (default)")
    p.add_argument("--task", choices=["fmb_rect", "fmb_circle_square", "usb", "key"],
                   help="Experiment 1: only this task (default all four; quick: usb)")
    p.add_argument("--quick", action="store_true", help="reduced version (a few minutes)")
    p.add_argument("--workers", type=int, help="parallel processes (default 2; Experiment 2 quick 1): "
                   "Experiment 2's rollouts, Experiment 1's stages (a task's trainings and evaluations)")
    p.add_argument("--controls", choices=["none", "zeroed", "all"], help="touch controls: IMU zeroed at "
                   "test time (zeroed), also a proprio policy trained without touch (all: the full "
                   "run's default; quick: zeroed), or none")
    p.add_argument("--train-steps", type=int, help="optimisation steps (default: the cpu preset's)")
    p.add_argument("--search-anchor", action="store_true",
                   help="Experiment 1: record every touch search walking its rings from one side and condition "
                   "the policies on the hand's offset from the first touch (PolicyConfig.search_anchor)")
    p.add_argument("--perturb", type=float, metavar="MM", help="Experiment 1: the demonstrations' commands "
                   "wander this much in the air (collect --perturb; default 3, 0 off)")
    p.add_argument("--search-pattern", choices=SEARCH_PATTERNS, help="Experiment 1: the demonstrator's touch "
                   "search (collect --search-pattern; default grid)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import dataclasses

    if args.experiment == 1:
        return run_exp1(args)
    if args.task or args.search_anchor or args.perturb is not None or args.search_pattern:
        print("error: --task, --search-anchor, --search-pattern and --perturb are Experiment 1's (--experiment 1)")
        return 2

    from trantac.evaluation.pipeline import full_config, quick_config, run_demo

    cfg = quick_config() if args.quick else full_config()
    changes = {k: v for k, v in (("workers", args.workers), ("controls", args.controls),
                                  ("train_steps", args.train_steps)) if v is not None}
    try:
        cfg = dataclasses.replace(cfg, **changes)
    except ValueError as exc:
        raise UserError(exc) from None
    run_demo(args.out, cfg, progress=not args.quiet)
    return 0  # the goals are reported (results.json "goals"), not turned into an exit code


def run_exp1(args: argparse.Namespace) -> int:
    import dataclasses

    from trantac.evaluation.pipeline_exp1 import Exp1DemoConfig, quick_config, run_exp1_demo

    if args.controls is not None:
        print("error: --controls is Experiment 2's; Experiment 1 always runs its controls")
        return 2
    cfg = quick_config() if args.quick else Exp1DemoConfig()
    changes = {k: v for k, v in (("workers", args.workers), ("train_steps", args.train_steps),
                                  ("perturb_mm", args.perturb), ("search_pattern", args.search_pattern))
               if v is not None}
    if args.search_anchor:
        changes["search_anchor"] = True
    if args.task:
        changes["tasks"] = (args.task,)
        changes["protocol"] = dataclasses.replace(cfg.protocol, task=args.task)
    try:
        cfg = dataclasses.replace(cfg, **changes)
    except ValueError as exc:
        print(f"error: {exc}")
        return 2
    run_exp1_demo(args.out, cfg, progress=not args.quiet)
    return 0
