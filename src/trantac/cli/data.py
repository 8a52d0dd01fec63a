"""`trantac data info | check | plot | contacts | export`: look at a demonstration store,
or write it in LeRobot's dataset format."""

from __future__ import annotations

import argparse
import json
import sys

from trantac.cli.inputs import intact_episode, open_store
from trantac.errors import UserError, message_of


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("data", help="summarise, validate and plot a demonstration store")
    s = p.add_subparsers(dest="data_command", metavar="ACTION", required=True)
    info = s.add_parser("info", help="episodes, durations, success, bytes per second")
    info.add_argument("store")
    info.add_argument("--json", action="store_true", help="machine-readable output")
    info.set_defaults(func=_info)
    check = s.add_parser("check", help="find every inconsistency; exit 1 on any error")
    check.add_argument("store")
    check.add_argument("--no-checksums", action="store_true", help="skip the crc32 of every array")
    check.add_argument("--strict", action="store_true", help="warnings fail the check too")
    check.set_defaults(func=_check)
    plot = s.add_parser("plot", help="IMU, forces and trajectory of one episode, contacts marked")
    plot.add_argument("store")
    plot.add_argument("--episode", type=int, default=None, help="episode index (default: first)")
    plot.add_argument("--out", default="episode.png", help="PNG to write")
    plot.set_defaults(func=_plot)
    con = s.add_parser("contacts", help="how consistently the contact transient predicts the correction")
    con.add_argument("store")
    con.set_defaults(func=_contacts)
    _register_export(s)


def _register_export(s) -> None:
    from trantac.data.video_io import CODECS

    ex = s.add_parser("export", help="write the store in another tool's dataset format (LeRobot v3.0)")
    ex.add_argument("store")
    ex.add_argument("out", help="dataset folder to create (must not exist or be empty)")
    ex.add_argument("--format", choices=["lerobot"], default="lerobot", help="dataset format")
    ex.add_argument("--codec", choices=CODECS, default="h264",
                    help="wrist video codec: h264/av1 are lossy, lossless decodes every pixel as stored")
    ex.add_argument("--crf", type=int, default=18, help="quality of the lossy codecs (lower: better)")
    ex.add_argument("--episodes", type=int, nargs="+", default=None, help="store episode indices (default: all)")
    ex.set_defaults(func=_export)


def _info(args) -> int:
    from trantac.data.summary import format_summary, summarise

    open_store(args.store)
    s = summarise(args.store)
    if args.json:
        s["success"] = [[*k, *v] for k, v in s["success"].items()]
        print(json.dumps(s, indent=1))
    else:
        print(format_summary(s))
    return 0


def _check(args) -> int:
    from pathlib import Path

    from trantac.data.check import check_store

    if not Path(args.store).exists():  # a damaged store is check's to report; a typo is not
        raise UserError(f"{args.store} does not exist: give a store written by `trantac collect`")
    problems = check_store(args.store, checksums=not args.no_checksums)
    for p in problems:
        print(p)
    n_err = sum(p.severity == "error" for p in problems)
    n_warn = len(problems) - n_err
    print(f"{args.store}: {n_err} error(s), {n_warn} warning(s)", file=sys.stderr)
    return 1 if n_err or (args.strict and n_warn) else 0


def _plot(args) -> int:
    from trantac.data.episode_plot import plot_episode

    index = intact_episode(args.store, args.episode).index
    print(plot_episode(args.store, index, args.out))
    return 0


def _contacts(args) -> int:
    from trantac.data.contacts import format_contacts

    open_store(args.store)
    print(format_contacts(args.store))
    return 0


def _export(args) -> int:
    from trantac._extras import MissingExtraError
    from trantac.data.export_lerobot import LeRobotExportConfig, export_lerobot
    from trantac.data.video_io import VideoSpec

    try:
        config = LeRobotExportConfig(video=VideoSpec(codec=args.codec, crf=args.crf))
        summary = export_lerobot(args.store, args.out, config, episodes=args.episodes)
    except (MissingExtraError, FileNotFoundError, FileExistsError, KeyError, ValueError) as exc:
        raise UserError(message_of(exc)) from None
    print(f"{summary.out}: LeRobot v3.0 dataset, {summary.episodes} episode(s), {summary.frames} frames, "
          f"{len(summary.tasks)} task(s), {len(summary.files)} files")
    return 0
