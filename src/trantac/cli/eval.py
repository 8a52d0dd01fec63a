"""`trantac eval exp2`: the paper's Experiment 2 (Table III) in simulation.

    trantac eval exp2 --policy runs/tactile/policy --out runs/exp2 --workers 2
    trantac eval exp2 --policy P --controls --proprio runs/proprio/policy

Eight objects x 3 deltas x 4 directions x 2 rollouts = 24 rollouts per object, fixed
seeds distinct from the training seeds. Prints the table in the paper's layout with the
paper's numbers beside ours; writes <run>.csv, <run>.json, exp2_all.json and exp2.png.
"""

from __future__ import annotations

import argparse
import sys


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("eval", help="evaluate a policy in closed loop (Experiments 1 and 2)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    esub = p.add_subparsers(dest="experiment", metavar="EXPERIMENT")
    e = esub.add_parser("exp2", help="Experiment 2: tactile-only insertion on 8 objects",
                        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    e.add_argument("--policy", required=True, help="checkpoint directory (config.json + model.safetensors)")
    e.add_argument("--out", default="runs/exp2", help="output directory (default runs/exp2)")
    e.add_argument("--workers", type=int, default=1, help="parallel rollout processes (default 1)")
    e.add_argument("--objects", help="comma list (default all 8)")
    e.add_argument("--deltas", default="1,2,3", help="deltas in mm (default 1,2,3)")
    e.add_argument("--rollouts-per-cell", type=int, default=2, help="per delta and direction (default 2)")
    e.add_argument("--seed-base", type=int, default=None, help="first rollout seed (default 7000000, the "
                   "protocol's; another value, e.g. 8000000, gives a held-out set of rollouts for checking "
                   "runtime settings chosen on the protocol's own; must be >= 1000000)")
    e.add_argument("--max-duration", type=float, default=8.0, help="s of simulated time per rollout (default 8)")
    e.add_argument("--zero-imu", action="store_true", help="only the IMU-zeroed control of --policy "
                   "(both tips' IMU readings zeroed before the policy and the tilt guard see them)")
    e.add_argument("--controls", action="store_true", help="also run the IMU-zeroed control")
    e.add_argument("--proprio", help="also run this policy trained without tactile input (variant proprio)")
    e.add_argument("--control-rollouts-per-cell", type=int, help="rollouts per cell of the controls "
                   "(default: --rollouts-per-cell)")
    e.add_argument("--latency", default="measured", help="inference latency charged to the simulated clock: "
                   "'measured' (default: each call's wall time, so a slow policy cannot look good in "
                   "simulation) or seconds (0: none)")
    e.add_argument("--ensemble-m", type=float, default=None, help="temporal ensembling weight constant m "
                   "(w_i = exp(-m i), i = 0 the oldest chunk; default -0.3: newest weighted most; ACT uses 0.01)")
    e.add_argument("--no-ensemble", action="store_true", help="execute the newest chunk only")
    e.add_argument("--interpolation", choices=["linear", "hold"], default="linear")
    e.add_argument("--inference-steps", type=int, help="diffusion sampler steps (default: the policy's)")
    e.add_argument("--policy-hz", type=float, default=12.0, help="policy calls per second: 12 (the paper's, "
                   "every second frame; default) or 24 (every frame)")
    e.add_argument("--no-tilt-guard", action="store_true", help="run without the tilt guard (runtime/tilt.py), "
                   "to measure what it adds")
    e.add_argument("--tilt-dead-band", type=float, help="tilt guard dead band, rad (default 0.035)")
    e.add_argument("--settle-hold", type=float, help="hold the hand still sideways for this many s after "
                   "the first touch (runtime/settle.py; default 1.0; 0 turns it off; 0.125-1.0 were measured)")
    e.add_argument("--no-torsion-limit", action="store_true", help="without the torsion limit "
                   "(runtime/torsion.py): to measure what it does, never to deploy")
    e.add_argument("--quiet", action="store_true", help="no progress bars")
    e.add_argument("--record", metavar="FILE.rrd", help="first record the protocol's first rollouts of --policy "
                   "to this rerun file (extra viz; open it with `rerun FILE.rrd`): IMU, image, pose, wrench, chunks")
    e.add_argument("--record-rollouts", type=int, default=1, help="rollouts to record with --record (default 1)")
    e.set_defaults(func=run_exp2_cli)
    from trantac.cli.eval_exp1 import register_exp1
    from trantac.cli.eval_offline import register_offline
    from trantac.cli.eval_seeds import register_seeds

    register_exp1(esub)
    register_offline(esub)
    register_seeds(esub)
    p.set_defaults(func=lambda args: (p.print_help(), 2)[1])


def build_config(args):
    from trantac.evaluation.protocol import OBJECTS, Exp2Config
    from trantac.runtime import EnsembleConfig, LoopConfig
    from trantac.runtime.settle import SettleConfig
    from trantac.runtime.tilt import TiltGuardConfig
    from trantac.runtime.torsion import TorsionConfig

    latency = args.latency if args.latency == "measured" else float(args.latency)
    ens = EnsembleConfig(enabled=not args.no_ensemble, **({} if args.ensemble_m is None else {"m": args.ensemble_m}))
    band = {} if args.tilt_dead_band is None else {"dead_band_rad": args.tilt_dead_band}
    guard = TiltGuardConfig(enabled=not args.no_tilt_guard, **band)
    loop = LoopConfig(latency=latency, policy_hz=args.policy_hz, ensemble=ens, interpolation=args.interpolation, tilt_guard=guard,
                      settle=SettleConfig.from_hold(args.settle_hold),
                      torsion=TorsionConfig(enabled=not args.no_torsion_limit))
    objects = tuple(args.objects.split(",")) if args.objects else OBJECTS
    deltas = tuple(float(d) for d in args.deltas.split(","))
    seeds = {} if args.seed_base is None else {"seed_base": args.seed_base}
    return Exp2Config(objects=objects, deltas_mm=deltas, rollouts_per_cell=args.rollouts_per_cell,
                      max_duration_s=args.max_duration, loop=loop, **seeds)


def run_exp2_cli(args: argparse.Namespace) -> int:
    from trantac.cli.inputs import policy_dir
    from trantac.errors import UserError
    from trantac.evaluation.exp2 import PretrainedPolicy
    from trantac.evaluation.run import EvalRun, evaluate, standard_runs

    for d in [args.policy] + ([args.proprio] if args.proprio else []):
        policy_dir(d)  # before --out or a worker exists
    if args.workers < 1:
        raise UserError("--workers must be >= 1")
    try:
        cfg = build_config(args)
    except ValueError as exc:
        raise UserError(exc) from None
    if args.record and _record(args, cfg) != 0:
        return 2
    if args.zero_imu:
        runs = [EvalRun("imu_zeroed", PretrainedPolicy(args.policy, num_inference_steps=args.inference_steps),
                        cfg.with_imu_zeroed())]
    else:
        import dataclasses

        ccfg = (dataclasses.replace(cfg, rollouts_per_cell=args.control_rollouts_per_cell)
                if args.control_rollouts_per_cell else None)
        runs = standard_runs(args.policy, cfg, controls=args.controls, proprio=args.proprio,
                             control_cfg=ccfg, steps=args.inference_steps)
    evaluate(runs, args.out, workers=args.workers, progress=not args.quiet)
    print(f"wrote {args.out}/exp2.png, exp2_all.json and per-run CSV/JSON")
    return 0


def _record(args: argparse.Namespace, cfg) -> int:
    """The first --record-rollouts rollouts of the protocol, in this process, to --record."""
    from trantac.evaluation.exp2 import PretrainedPolicy, SimWorldFactory
    from trantac.evaluation.recording import record_rollouts
    from trantac.evaluation.rollout import uses_vision

    if not args.record.endswith(".rrd") or args.record_rollouts < 1:
        print("error: --record needs a FILE.rrd and --record-rollouts >= 1", file=sys.stderr)
        return 2
    run_cfg = cfg.with_imu_zeroed() if args.zero_imu else cfg
    policy = PretrainedPolicy(args.policy, num_inference_steps=args.inference_steps)()
    world = SimWorldFactory(render=uses_vision(policy))()
    try:
        results = record_rollouts(world, policy, run_cfg.specs()[:args.record_rollouts], run_cfg, args.record)
    except ImportError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    ok = sum(r.success for r in results)
    print(f"wrote {args.record}: {len(results)} rollout(s), {ok} succeeded", flush=True)
    return 0
