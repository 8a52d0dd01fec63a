"""`trantac eval offline`: a policy on recorded demonstrations, open loop (no simulation).

    trantac eval offline --policy runs/exp1/vision --dataset demos.zarr --episodes 0-4 --out runs/offline

Feeds each episode's recorded observations through the policy frame by frame and compares
its chunks with what the demonstration did next: the position error, and the frames on
which it would close the gripper early or open it while holding
(trantac.evaluation.offline). Writes offline.json and one plot per episode.
"""

from __future__ import annotations

import argparse


def register_offline(esub: argparse._SubParsersAction) -> None:
    e = esub.add_parser("offline", help="a policy on recorded demonstrations, open loop",
                        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    e.add_argument("--policy", required=True, help="checkpoint directory (config.json + model.safetensors)")
    e.add_argument("--dataset", required=True, help="demonstration store (zarr)")
    e.add_argument("--episodes", help="episode indices: a comma list and/or ranges A-B (default all)")
    e.add_argument("--out", default="runs/offline", help="output directory (default runs/offline)")
    e.add_argument("--lead", type=int, default=8, help="chunk rows judged for the gripper (default 8: 1/3 s)")
    e.add_argument("--plots", type=int, default=4, help="episodes to plot (default 4)")
    e.add_argument("--quiet", action="store_true", help="no progress bar")
    e.set_defaults(func=run_offline_cli)


def parse_episodes(text: str | None) -> list[int] | None:
    if not text:
        return None
    out: list[int] = []
    for part in text.split(","):
        a, _, b = part.strip().partition("-")
        if not a.isdigit() or (b and not b.isdigit()):
            raise ValueError(f"--episodes: {part!r} is neither an index nor a range A-B")
        out += list(range(int(a), int(b) + 1)) if b else [int(a)]
    return out


def run_offline_cli(args: argparse.Namespace) -> int:
    import json
    from pathlib import Path

    from trantac.errors import UserError, message_of
    from trantac.data import WindowDataset
    from trantac.evaluation.offline import plot_episode, replay_episodes, summarize
    from trantac.policy import PolicyRunner
    from trantac.provenance import provenance

    try:
        episodes = parse_episodes(args.episodes)
        runner = PolicyRunner.from_pretrained(args.policy)
        ds = WindowDataset.for_policy(args.dataset, runner.config, episodes=episodes,
                                      images=runner.config.uses_vision)
        eps = replay_episodes(runner, ds, lead=args.lead, progress=not args.quiet)
    except (FileNotFoundError, KeyError, ValueError) as exc:
        raise UserError(message_of(exc)) from None
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    summary = summarize(eps)
    per = {str(e.index): summarize([e]) for e in eps}
    (out / "offline.json").write_text(json.dumps({"policy": str(args.policy), "dataset": str(args.dataset),
                                                  "lead": args.lead, **summary, "per_episode": per,
                                                  **provenance()}, indent=2))
    for e in eps[:max(args.plots, 0)]:
        plot_episode(e, out / f"offline_ep{e.index}.png")
    c, o = summary["early_close"], summary["early_open"]
    print(f"{summary['episodes']} episodes, {summary['frames']} frames: position error median "
          f"{summary['position_error_mm']['median']:.2f} mm (p90 {summary['position_error_mm']['p90']:.2f}), "
          f"at the chunk's end {summary['chunk_end_error_mm']['median']:.2f} mm "
          f"(p90 {summary['chunk_end_error_mm']['p90']:.2f}); orientation error median "
          f"{summary['rotation_error_deg']['median']:.2f} deg (p90 {summary['rotation_error_deg']['p90']:.2f})")
    print(f"  closes early on {c['frames']} of {c['of']} open frames; opens early on {o['frames']} of "
          f"{o['of']} holding frames")
    print(f"  written to {out / 'offline.json'} and {min(len(eps), max(args.plots, 0))} plot(s)")
    return 0
