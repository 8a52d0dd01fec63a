"""`trantac eval exp1`: the paper's Experiment 1 (Table II) in simulation, one task per call.

    trantac eval exp1 --task fmb_rect --policy runs/exp1/trantac_fmb_rect --out runs/exp1/eval
    trantac eval exp1 --task usb --policy P --imu-zeroed          # the no-touch control
    trantac eval exp1 --task key --policy P --rollouts 60 --seed-base 8000000   # held out

N rollouts (default the paper's 20) from the training distribution of starts on env seeds
no demonstration used; success from the simulator's ground truth, 95 % Wilson intervals,
time to insert, largest contact and wrist forces, where failures end. Writes <run>.csv and
<run>.json per run, and exp1_all.json, exp1.png and Table II over every run in --out.
"""

from __future__ import annotations

import argparse


def register_exp1(esub: argparse._SubParsersAction) -> None:
    e = esub.add_parser("exp1", help="Experiment 1: grasp and insert on four tasks (Table II)",
                        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    e.add_argument("--task", required=True, choices=["fmb_rect", "fmb_circle_square", "usb", "key"])
    e.add_argument("--policy", required=True, help="checkpoint directory (config.json + model.safetensors)")
    e.add_argument("--out", default="runs/exp1", help="output directory (default runs/exp1)")
    e.add_argument("--rollouts", type=int, default=20, help="rollouts (default 20, the paper's)")
    e.add_argument("--seed-base", type=int, default=None, help="first env seed (default 7000000, the "
                   "protocol's; 8000000 for a held-out grid; must be >= 1000000)")
    e.add_argument("--workers", type=int, default=1, help="parallel rollout processes (default 1)")
    e.add_argument("--no-aids", action="store_true", help="without the row's runtime aids (tilt guard, "
                   "touch settle)")
    e.add_argument("--also-no-aids", action="store_true", help="run with and without the aids (the second "
                   "run only where the row has an aid)")
    e.add_argument("--tilt-guard", action="store_true", help="turn on the tilt guard for a row that reads the "
                   "tips (off in Experiment 1: it lowered the TranTac row on the protocol grid)")
    e.add_argument("--imu-zeroed", action="store_true", help="the no-touch control: both tips' IMU readings "
                   "zeroed before the policy and the tilt guard see them")
    e.add_argument("--ft-noise-scale", type=float, default=1.0, help="x the wrist F/T sensor's noise "
                   "(default 1; 0 ideal, 2 twice)")
    e.add_argument("--latency", default="measured", help="inference latency charged to the simulated clock: "
                   "'measured' (default: each call's wall time) or seconds")
    e.add_argument("--max-duration", type=float, default=None, help="s of simulated time per rollout "
                   "(default: the env's limit, 40)")
    e.add_argument("--clearance", type=float, default=0.25, help="hole clearance per side, mm (default 0.25)")
    e.add_argument("--inference-steps", type=int, help="diffusion sampler steps (default: the policy's)")
    e.add_argument("--policy-hz", type=float, default=12.0, help="policy calls per second: 12 (the paper's, "
                   "every second frame; default) or 24 (every frame)")
    e.add_argument("--gripper-latch", action="store_true", help="close the gripper only after 3 policy calls "
                   "in a row ask for it, then keep it closed (runtime/gripper_latch.py; reads no sensor, so "
                   "every row may have it)")
    e.add_argument("--no-torsion-limit", action="store_true", help="without the torsion limit "
                   "(runtime/torsion.py): to measure what it does, never to deploy")
    e.add_argument("--quiet", action="store_true", help="no progress bars")
    e.set_defaults(func=run_exp1_cli)


def build_exp1_config(args):
    import dataclasses

    from trantac.evaluation.exp1_protocol import EXP1_SEED_BASE, Exp1Config, exp1_loop
    from trantac.runtime.torsion import TorsionConfig

    latency = args.latency if args.latency == "measured" else float(args.latency)
    loop = dataclasses.replace(exp1_loop(), latency=latency, policy_hz=args.policy_hz,
                               torsion=TorsionConfig(enabled=not args.no_torsion_limit))
    duration = {} if args.max_duration is None else {"max_duration_s": args.max_duration}
    cfg = Exp1Config(task=args.task, rollouts=args.rollouts,
                     seed_base=EXP1_SEED_BASE if args.seed_base is None else args.seed_base,
                     loop=loop, aids=not args.no_aids, ft_noise_scale=args.ft_noise_scale,
                     clearance=args.clearance * 1e-3, **duration)
    cfg = cfg.with_gripper_latch() if args.gripper_latch else cfg
    cfg = cfg.tilt_guard_on() if args.tilt_guard else cfg
    return cfg.with_imu_zeroed() if args.imu_zeroed else cfg


def run_exp1_cli(args: argparse.Namespace) -> int:
    import dataclasses

    from trantac.cli.inputs import policy_dir
    from trantac.errors import UserError
    from trantac.evaluation.exp1_run import Exp1Run, combine_exp1, evaluate_exp1_run, run_name
    from trantac.evaluation.exp2 import PretrainedPolicy
    from trantac.policy.policy_dir import load_config

    policy_dir(args.policy)  # a missing, unreadable or pickled checkpoint: one line, before --out exists
    if args.workers < 1:
        raise UserError("--workers must be >= 1")
    try:
        cfg = build_exp1_config(args)
    except ValueError as exc:
        raise UserError(exc) from None
    pcfg = load_config(args.policy)
    bare = args.also_no_aids and cfg.has_aids(pcfg.uses_imu, pcfg.uses_force)
    cfgs = [cfg] + ([dataclasses.replace(cfg, aids=False)] if bare else [])
    if args.also_no_aids and not bare:
        print(f"--also-no-aids: a {pcfg.variant} row has no aid in this protocol; one run")
    policy = PretrainedPolicy(args.policy, num_inference_steps=args.inference_steps)
    for c in cfgs:
        try:
            _, _, text = evaluate_exp1_run(Exp1Run(run_name(pcfg.variant, c), policy, c), args.out, args.workers,
                                           progress=not args.quiet)
        except ValueError as exc:
            raise UserError(exc) from None
        print(text + "\n")
    print(combine_exp1(args.out))
    print(f"wrote {args.out}/exp1.png, exp1_all.json and per-run CSV/JSON")
    return 0
