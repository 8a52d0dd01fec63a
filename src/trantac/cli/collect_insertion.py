"""`trantac collect --task fmb_rect|fmb_circle_square|usb|key`: record the Experiment 1
demonstrations, or measure the demonstrator (`--evaluate-demonstrator`) on held-out
seeds, with or without its contact strategy, at one or more clearances."""

from __future__ import annotations

import argparse
import json

from trantac.demonstrators.touch_search import SEARCH_PATTERNS
from trantac.provenance import provenance

INSERTION_TASKS = ("fmb_rect", "fmb_circle_square", "usb", "key")
HELD_OUT_SEED = 9_000_000  # evaluation seeds start here, far from the collections' and tuning's


def add_arguments(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("Experiment 1 tasks (--task fmb_rect, fmb_circle_square, usb, key)")
    g.add_argument("--clearance", default="0.25", metavar="MM[,MM]",
                   help="hole clearance per side in mm (default 0.25, i.e. 0.5 mm in total); with "
                   "--evaluate-demonstrator a comma list runs each")
    g.add_argument("--through-loop", action="store_true",
                   help="record through the runtime's control loop (250 Hz targets, admittance, safety) "
                   "instead of the env's per-frame ramps: the windows a policy then sees in closed loop")
    g.add_argument("--perturb", type=float, default=0.0, metavar="MM",
                   help="disturb the executed command by this standard deviation (mm per horizontal axis, "
                   "upwards only in z) while the hand moves in the air; the store keeps the demonstrator's "
                   "own command, so the demonstrations show the way back onto the path (default 0: none)")
    g.add_argument("--perturb-settle", type=float, default=0.12, metavar="S",
                   help="with --perturb: the time constant (s) with which the disturbance decays once the "
                   "hand's target has arrived (default 0.12); longer keeps more frames of the way back to a "
                   "grasp or over the hole, where the fingers close or the descent starts")
    g.add_argument("--dagger", metavar="POLICY_DIR",
                   help="the trained policy drives each episode through the control loop until a hand-over "
                   "drawn in --handover, the demonstrator after; every frame is labelled with the "
                   "demonstrator's command (DAgger: demonstrations from the policy's own states)")
    g.add_argument("--handover", default="1,6", metavar="S,S",
                   help="with --dagger: the range (s after the start) the hand-over is drawn from (default 1,6)")
    g.add_argument("--search-side", type=float, default=0.0, choices=[0.0, 1.0, -1.0],
                   help="the side each ring of the touch search is walked round from: 0 draws it per "
                   "episode (default), 1 or -1 fixes it (the next touch point then depends on the offset "
                   "from the first touch alone, which PolicyConfig.search_anchor shows a policy)")
    g.add_argument("--search-pattern", choices=SEARCH_PATTERNS, default="grid",
                   help="how the touch search picks its points: grid (rings of a square grid, then the "
                   "grid half a pitch over; default) or random (each point drawn afresh over the disc, "
                   "so the next touch depends on where the opening is seen, not on the touches before)")
    g.add_argument("--grasp-offset", type=float, default=0.0, metavar="MM",
                   help="grasp each part deliberately off its centre along the pads' face by up to this many "
                   "mm (uniform, random sign; the demonstrator carries it accordingly), so that the "
                   "demonstrations show off-centre parts carried to the hole (default 0: none)")
    g.add_argument("--no-contact-strategy", action="store_true",
                   help="with --evaluate-demonstrator: the ablation that goes straight down and pushes")
    g.add_argument("--both-strategies", action="store_true",
                   help="with --evaluate-demonstrator: run with and without the contact strategy")


def _clearances(text: str) -> list[float]:
    values = [float(x) * 1e-3 for x in str(text).split(",") if x.strip()]
    if not values or any(not 0 < v < 0.01 for v in values):
        raise SystemExit(f"trantac collect: --clearance must be mm values in (0, 10), got {text!r}")
    return values


def _handover(text: str) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in str(text).split(","))
    except ValueError:
        raise SystemExit(f"trantac collect: --handover must be two seconds, low,high, got {text!r}") from None
    if not 0 <= lo <= hi:
        raise SystemExit(f"trantac collect: --handover must be 0 <= low <= high, got {text!r}")
    return lo, hi


def _perturb_m(mm: float) -> float:
    from trantac.demonstrators.perturb import MAX_STD_M

    if not 0 <= mm * 1e-3 <= MAX_STD_M:
        raise SystemExit(f"trantac collect: --perturb must be mm in [0, {1e3 * MAX_STD_M:g}] "
                         f"(a disturbance, not a new task), got {mm}")
    return mm * 1e-3


def run_insertion(args) -> int:
    _perturb_m(args.perturb)
    if not args.perturb_settle > 0:
        raise SystemExit(f"trantac collect: --perturb-settle must be > 0 s, got {args.perturb_settle}")
    if args.evaluate_demonstrator:
        return _evaluate(args)
    if not args.out:
        raise SystemExit("trantac collect: --out PATH is required")
    from trantac.data.record_insertion import InsertionCollectConfig, collect_insertion

    cfg = InsertionCollectConfig(task=args.task, episodes=args.episodes, images=not args.no_images,
                                 base_seed=args.seed, clearance=_clearances(args.clearance)[0],
                                 keep_failures=args.keep_failures, perturb_mm=args.perturb,
                                 perturb_settle_s=args.perturb_settle, search_side=args.search_side,
                                 search_pattern=args.search_pattern, grasp_offset_mm=args.grasp_offset)
    from trantac.cli.collect import print_collected

    collect = collect_insertion
    if args.through_loop:
        from trantac.evaluation.exp1_record import collect_through_loop as collect
    if args.dagger:
        from functools import partial

        from trantac.evaluation.exp1_dagger import collect_dagger

        collect = partial(collect_dagger, policy_dir=args.dagger, handover_s=_handover(args.handover))
    print_collected(args.out, collect(args.out, cfg, progress=not args.quiet))
    return 0


def _evaluate(args) -> int:
    from trantac.demonstrators.insertion_eval import evaluate_task, format_results

    strategies = [True, False] if args.both_strategies else [not args.no_contact_strategy]
    seed = HELD_OUT_SEED if args.seed == 0 else args.seed
    from trantac.demonstrators.insertion import InsertionDemoConfig
    from trantac.demonstrators.perturb import PerturbConfig

    demo = InsertionDemoConfig(perturb=PerturbConfig(std=_perturb_m(args.perturb), settle_tau=args.perturb_settle),
                               search_pattern=args.search_pattern)
    results = [evaluate_task(args.task, episodes=args.episodes, seed_base=seed, clearance=c,
                             contact_strategy=s, cfg=demo, progress=not args.quiet)
               for c in _clearances(args.clearance) for s in strategies]
    print(f"held-out seeds {seed}..{seed + args.episodes - 1} per row (--seed 0 means {HELD_OUT_SEED})")
    print(format_results(results))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"results": [r.as_dict() for r in results], **provenance()}, f, indent=1)
    with_touch = [r for r in results if r.contact_strategy]
    return 0 if all(r.rate >= 0.95 for r in with_touch) else 1
