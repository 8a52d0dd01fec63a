"""`trantac train`: train a policy variant on a demonstration store.

    trantac train --dataset demos.zarr --policy tactile --preset cpu --out runs/tactile
    torchrun --nproc_per_node 2 -m trantac.cli.main train --dataset ... --out ...
    trantac train --distill runs/tactile --dataset demos.zarr --out runs/tactile_student
    trantac train --distill runs/tactile --student-head mlp --dataset demos.zarr --out runs/tactile_mlp

--distill trains a consistency student of a trained policy (trantac.training.distill):
the teacher's network, weights, normaliser and settings; it samples in 1..N steps
(`--inference-steps` of `trantac eval`; its default is recorded in its config.json).
--student-head mlp gives it a small MLP in place of the U-Net (trantac.policy.mlp_head),
learnt along the teacher's trajectories with the teacher's encoders frozen: the fastest
chunk on a CPU.

Re-running the same command after a crash resumes from the last checkpoint in --out.
"""

from __future__ import annotations

import argparse
import sys

from trantac.errors import UserError, message_of
from trantac.policy.config import DENOISERS, PRESETS, VARIANTS


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("train", help="train a policy (trantac, vision, vision_force, tactile, proprio)",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--dataset", required=True, help="demonstration store (zarr) written by `trantac collect`")
    p.add_argument("--policy", default="trantac", choices=sorted(VARIANTS), help="variant (default trantac)")
    p.add_argument("--preset", default="cpu", choices=PRESETS, help="network size (default cpu)")
    p.add_argument("--out", required=True, help="output directory (policy, checkpoints, loss.png)")
    p.add_argument("--steps", type=int, help="optimisation steps (preset default: cpu 6000)")
    p.add_argument("--batch-size", type=int, help="global batch size (split over DDP processes)")
    p.add_argument("--lr", type=float, help="peak learning rate")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=1,
                   help="torch threads per process (default 1; on shared cores more threads are slower)")
    p.add_argument("--checkpoint-every", type=int, default=500, help="steps between checkpoints")
    p.add_argument("--episodes", help="comma-separated episode indices to train on (default all)")
    p.add_argument("--imu-patch", type=int, help="IMU samples per transformer token (1 = per sample)")
    p.add_argument("--dropout", type=float, help="dropout of the encoders and fusion (cpu preset 0, paper 0.1)")
    p.add_argument("--imu-tilt-mix", type=float,
                   help="cross-axis tilt augmentation R in [0, 1), into the axis each sample's touch does "
                        "not turn (trantac.training.tilt_mix; the presets: 0.5; 0 turns it off)")
    p.add_argument("--grasping", choices=("auto", "on", "off"), default="auto",
                   help="the conditioning for demonstrations that grasp (absolute height, the gripper's "
                        "opening: trantac.policy.config.GRASPING_CHANGES); auto: where the demonstrations "
                        "open or close the gripper, as Experiment 1's do")
    p.add_argument("--search-anchor", metavar="TASK",
                   help="condition on the hand's offset from where it first came down over TASK's port "
                        "(PolicyConfig.search_anchor, the spec from trantac.sim.insertion.tasks.search_anchor); "
                        "an Experiment 1 task: fmb_rect, fmb_circle_square, usb, key")
    p.add_argument("--vision-pretrained", help="torchvision resnet18 weights (.safetensors) for --preset paper")
    p.add_argument("--set", dest="config_set", action="append", default=[], metavar="FIELD=VALUE",
                   help="any PolicyConfig field over the preset, VALUE in JSON (repeatable), e.g. "
                        "--set vision_downsample=3 --set vision_keypoints=32")
    p.add_argument("--train-set", dest="train_set", action="append", default=[], metavar="FIELD=VALUE",
                   help="any TrainConfig field over the preset's settings, VALUE in JSON (repeatable), e.g. "
                        "--train-set image_jitter=0.3 --train-set image_color=0.4")
    p.add_argument("--distill", metavar="TEACHER_DIR",
                   help="distil a consistency student from this trained policy directory (--policy, --preset "
                        "and the network options come from the teacher)")
    p.add_argument("--student-head", choices=DENOISERS, default="unet",
                   help="with --distill: the student's denoiser, the teacher's U-Net (consistency "
                        "distillation) or a small MLP (trajectory distillation; default unet)")
    p.add_argument("--solver-steps", type=int, help="with --distill: the teacher's DDIM-N grid to distil along "
                                                    "(default 10)")
    p.add_argument("--device", default="cpu", help="cpu or cuda")
    p.add_argument("--no-resume", action="store_true", help="refuse to continue an existing run in --out")
    p.add_argument("--quiet", "--no-progress", dest="no_progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from trantac.data import WindowDataset
    from trantac.policy.config import IMAGE_KEY, make_config
    from trantac.training import NonFiniteLossError, ResumeMismatchError, Trainer, preset_settings
    from trantac.training.distributed import local_device

    if args.no_resume and (Path(args.out) / "checkpoints" / "latest").exists():
        print(f"error: {args.out} already holds a run; drop --no-resume to continue it", file=sys.stderr)
        return 2
    if args.student_head != "unet" and not args.distill:
        print("error: --student-head is the head of a distilled student; give --distill TEACHER_DIR", file=sys.stderr)
        return 2
    if args.distill:
        return _run_distill(args)
    overrides = {}
    if args.imu_patch is not None:
        overrides["imu_patch"] = args.imu_patch
    if args.dropout is not None:
        overrides["dropout"] = args.dropout
    if args.vision_pretrained:
        overrides.update(vision_pretrained=args.vision_pretrained, vision_backbone="resnet18")
    try:
        if args.search_anchor:
            overrides["search_anchor"] = _task_anchor(args.search_anchor)
        overrides.update(_config_settings(args.config_set))
        # the probe only sets the dataset's horizons and windows; with the grasping changes
        # in it (unless they are off) overrides that need them (absolute_height) validate
        probe = make_config(args.policy, args.preset, grasping=args.grasping != "off", **overrides)
        episodes = [int(e) for e in args.episodes.split(",")] if args.episodes else None
        ds = WindowDataset.for_policy(args.dataset, probe, episodes=episodes, images=probe.uses_vision)
        grasping = {"on": True, "off": False}.get(args.grasping, ds.gripper_moves)
        if probe.uses_vision:
            if not ds.has_images:
                print(f"error: {args.dataset} has no images; variant {args.policy!r} needs them", file=sys.stderr)
                return 2
            overrides["image_shape"] = tuple(ds[0][IMAGE_KEY].shape[1:])
        pcfg = make_config(args.policy, args.preset, grasping=grasping, **overrides)
        tset = preset_settings(args.preset, pcfg)
        tcfg = _train_config(args, tset)
        trainer = Trainer(pcfg, tcfg, ds, args.out, device=local_device(args.device), resume=not args.no_resume)
        out = trainer.train()
    except NonFiniteLossError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    except (FileNotFoundError, KeyError, ValueError, ResumeMismatchError) as exc:
        raise UserError(message_of(exc)) from None
    if trainer.is_main:
        print(f"policy written to {out} (loss curve {Path(out) / 'loss.png'})")
    return 0


def _task_anchor(task: str) -> tuple[float, float, float, float]:
    from trantac.sim.insertion.parts import TASKS, get_task
    from trantac.sim.insertion.tasks import search_anchor

    if task not in TASKS:
        raise ValueError(f"--search-anchor takes an Experiment 1 task ({', '.join(TASKS)}), got {task!r}")
    return search_anchor(get_task(task))


def _config_settings(items: list[str], cls=None, option: str = "--set") -> dict:
    """--set FIELD=VALUE items -> overrides of `cls`'s fields (default PolicyConfig); VALUE
    is JSON (a bare word is a string). Unknown fields are refused here rather than deep in
    the config."""
    import dataclasses
    import json

    from trantac.policy.config import PolicyConfig

    cls = cls or PolicyConfig
    fields = {f.name for f in dataclasses.fields(cls)}
    out = {}
    for item in items:
        name, sep, raw = item.partition("=")
        name = name.strip().replace("-", "_")
        if not sep or not name:
            raise ValueError(f"{option} takes FIELD=VALUE, got {item!r}")
        if name not in fields:
            raise ValueError(f"{option}: {cls.__name__} has no field {name!r}")
        try:
            value = json.loads(raw)
        except json.JSONDecodeError:
            value = raw
        out[name] = tuple(value) if isinstance(value, list) else value
    return out


def _train_config(args: argparse.Namespace, settings: dict):
    """The preset's (or the distillation's) training settings with the command line's overrides."""
    from trantac.training import TrainConfig

    extra = _config_settings(args.train_set, TrainConfig, "--train-set")
    flagged = sorted(set(extra) & {"seed", "num_threads", "checkpoint_every", "progress"})
    if flagged:
        raise ValueError(f"--train-set: {flagged} have their own options (--seed, --threads, "
                         f"--checkpoint-every, --quiet)")
    settings = {**settings, **extra}
    for name, value in (("steps", args.steps), ("batch_size", args.batch_size), ("lr", args.lr),
                        ("imu_tilt_mix", args.imu_tilt_mix)):
        if value is not None:
            settings[name] = value
    return TrainConfig(seed=args.seed, num_threads=args.threads, checkpoint_every=args.checkpoint_every,
                       progress=not args.no_progress, **settings)


def _run_distill(args: argparse.Namespace) -> int:
    from trantac.data import WindowDataset
    from trantac.training import NonFiniteLossError, ResumeMismatchError, Trainer
    from trantac.training.distill import DistillObjective, distill_settings
    from trantac.training.distributed import local_device

    try:
        solver = {} if args.solver_steps is None else {"solver_steps": args.solver_steps}
        objective = DistillObjective(args.distill, device=local_device(args.device), head=args.student_head,
                                     **solver)
        cfg = objective.config
        episodes = [int(e) for e in args.episodes.split(",")] if args.episodes else None
        ds = WindowDataset.for_policy(args.dataset, cfg, episodes=episodes, images=cfg.uses_vision)
        tset = distill_settings(cfg)
        tcfg = _train_config(args, tset)
        trainer = Trainer(cfg, tcfg, ds, args.out, device=local_device(args.device), resume=not args.no_resume,
                          objective=objective)
        out = trainer.train()
    except NonFiniteLossError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    except (FileNotFoundError, KeyError, ValueError, ResumeMismatchError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if trainer.is_main:
        print(f"student written to {out}: {cfg.distill_solver_steps} solver steps, samples in "
              f"{cfg.num_inference_steps} by default")
    return 0
