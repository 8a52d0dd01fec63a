"""`trantac collect`: record scripted demonstrations into a crash-safe zarr store, or
measure the demonstrator itself (`--evaluate-demonstrator`)."""

from __future__ import annotations

import argparse
import json

from trantac.cli.collect_insertion import INSERTION_TASKS, run_insertion
from trantac.cli.collect_insertion import add_arguments as add_insertion_arguments
from trantac.cli.inputs import check_names, object_names
from trantac.errors import UserError
from trantac.provenance import provenance


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("collect", help="record scripted demonstrations (zarr store)")
    p.add_argument("--task", default="slot", choices=["slot", *INSERTION_TASKS],
                   help="slot (Experiment 2's world, the default) or an Experiment 1 task: %(choices)s")
    p.add_argument("--object", default="prism40", choices=object_names(), metavar="OBJECT",
                   help="the slot world's object: %(choices)s (default %(default)s)")
    p.add_argument("--episodes", type=int, default=40, help="10 per direction for 40 (default)")
    p.add_argument("--out", help="store to create or append to (required unless --evaluate-demonstrator)")
    p.add_argument("--no-images", action="store_true", help="skip the wrist camera (tactile-only data)")
    p.add_argument("--seed", type=int, default=0, help="base seed: episode i uses seed + i")
    p.add_argument("--keep-failures", action="store_true", help="store failed demonstrations too")
    p.add_argument("--yaw-misalignment", type=float, default=None, metavar="RAD",
                   help="the hand's yaw off the slot's, drawn in +-RAD per episode, as a person aligns "
                   "by eye (default 0.03; 0: aligned exactly)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--evaluate-demonstrator", action="store_true",
                   help="measure the demonstrator on every object x delta x direction; records nothing")
    p.add_argument("--seeds", type=int, default=5, help="with --evaluate-demonstrator: rollouts per cell")
    p.add_argument("--objects", default=None, help="with --evaluate-demonstrator: comma list (default all 8)")
    p.add_argument("--json", default=None, help="with --evaluate-demonstrator: also write results here")
    add_insertion_arguments(p)
    p.set_defaults(func=_run)


def _run(args) -> int:
    if args.task in INSERTION_TASKS:
        return run_insertion(args)
    if args.evaluate_demonstrator:
        return _evaluate(args)
    if not args.out:
        raise UserError("--out PATH is required: the store to create or append to")
    from trantac.data.record import CollectConfig, collect

    extra = {} if args.yaw_misalignment is None else {"yaw_misalignment": args.yaw_misalignment}
    try:  # the config checks itself before the store is created
        cfg = CollectConfig(object=args.object, episodes=args.episodes, images=not args.no_images,
                            base_seed=args.seed, keep_failures=args.keep_failures, **extra)
    except ValueError as exc:
        raise UserError(exc) from None
    print_collected(args.out, collect(args.out, cfg, progress=not args.quiet))
    return 0


def print_collected(out: str, stats: dict) -> None:
    """What a collection did, then the store's summary (both worlds' collect)."""
    from trantac.data.summary import format_summary, summarise

    print(f"committed {stats['committed']} episodes after {stats['resumed_after']} already in the store "
          f"in {stats['seconds']:.1f} s ({stats['dropped']} failed attempts dropped, "
          f"{stats['failures_kept']} failures kept; peak contact force {stats['max_contact_force_n']:.2f} N)")
    print(format_summary(summarise(out)))


def _evaluate(args) -> int:
    from trantac.demonstrators.evaluate import OBJECTS, evaluate_demonstrator, format_table

    objects = check_names(args.objects, OBJECTS, "object") if args.objects else OBJECTS
    res = evaluate_demonstrator(objects=objects, seeds=args.seeds, progress=not args.quiet)
    print(format_table(res))
    if args.json:
        rows = [{"object": o, "delta_mm": d, "direction": r, "successes": c.successes, "trials": c.trials,
                 "max_contact_force_n": max(c.max_force)} for (o, d, r), c in res["cells"].items()]
        with open(args.json, "w") as f:
            json.dump({"seconds": res["seconds"], "cells": rows, **provenance()}, f, indent=1)
    worst = min(c.rate for c in res["cells"].values())
    return 0 if worst >= 0.95 else 1
