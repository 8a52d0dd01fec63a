"""`trantac eval seeds`: one figure over several training seeds, the mean with its spread.

    trantac eval seeds runs/eval_s0/tactile.json runs/eval_s1/tactile.json runs/eval_s2/tactile.json
    trantac eval seeds runs/exp1_s0 runs/exp1_s1 runs/exp1_s2 --out runs/exp1_seeds

Each RUN is a run JSON of `trantac eval exp1` or `eval exp2` (or a directory holding one),
of policies that differ in their training seed, measured on the same grid. Prints each
run's headline, the mean, standard deviation, worst and best (Experiment 1: also the
pooled successes with their 95 % Wilson interval); with --out, writes seeds.json and
seeds.png there.
"""

from __future__ import annotations

import argparse


def register_seeds(esub: argparse._SubParsersAction) -> None:
    e = esub.add_parser("seeds", help="the mean and spread of one figure over training seeds",
                        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    e.add_argument("runs", nargs="+", metavar="RUN", help="run JSONs (or directories holding one)")
    e.add_argument("--out", help="write seeds.json and seeds.png here")
    e.set_defaults(func=run_seeds_cli)


def run_seeds_cli(args: argparse.Namespace) -> int:
    from pathlib import Path

    from trantac.errors import UserError
    from trantac.evaluation.report import write_json
    from trantac.evaluation.seeds import combine_seeds, format_seeds, load_run, plot_seeds

    try:
        res = combine_seeds([load_run(r) for r in args.runs])
    except ValueError as exc:
        raise UserError(exc) from None
    print(format_seeds(res))
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        write_json(res, out / "seeds.json")
        plot_seeds(res, out / "seeds.png")
        print(f"wrote {out / 'seeds.json'} and {out / 'seeds.png'}")
    return 0
