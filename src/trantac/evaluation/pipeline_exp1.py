"""`trantac demo --experiment 1`: Experiment 1 in one call, per task:

    collect demonstrations with images (trantac.data.record_insertion)
 -> train the three variants: trantac (vision + tips), vision, vision_force (cpu preset)
 -> evaluate each on the protocol (trantac.evaluation.exp1_run), the TranTac policy also
    with its IMU zeroed (the no-touch control), every row with an aid also without it, and
    the F/T policy with its sensor's noise at 0 and twice the world's
 -> Table II beside the paper's, results.json with the forces, times and provenance.

Every stage resumes: a store that already holds the episodes is not collected again, a
variant whose training finished is not trained again (an unfinished one resumes from its
checkpoints), and a run whose <name>.json exists is not evaluated again.
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from trantac.evaluation.exp1_protocol import ROLLOUTS, TASKS, Exp1Config
from trantac.evaluation.report import write_json
from trantac.evaluation.workers import one_thread_worker

if TYPE_CHECKING:
    from trantac.data.record_insertion import InsertionCollectConfig

VARIANTS = ("trantac", "vision", "vision_force")
# The recipe of docs/BENCHMARKS.md's Experiment 1 rows, over the cpu preset with the
# grasping changes: the camera's finer map with more keypoints, the waypoint head, the
# height floor and the hand's world position; brightness and colour jitter in training;
# rollouts with the gripper latch. Chosen on the protocol grid (docs/findings.md,
# "Experiment 1 policies").
EXP1_POLICY = dict(vision_downsample=3, vision_keypoints=32, waypoint_aux_weight=1.0, height_floor=True,
                   absolute_xy=True)
EXP1_TRAIN = dict(image_jitter=0.5, image_color=0.3)
# and for the variant that reads the tips, their windows zeroed on half the samples
# (TrainConfig.imu_dropout): without it the TranTac policy read the carry from the tips'
# view of the hand's own motion and carried the plug away from the port.
EXP1_TRAIN_TIPS = dict(imu_dropout=0.5)
# x the world's F/T noise for the F/T policy's extra runs (1, the default, is its own row)
FT_NOISE_SWEEP = (0.0, 2.0)


# A policy that trains in seconds on two cores (the quick run's): the cpu preset's
# structure at the test suite's tiny sizes, with the camera at the recorded 96 x 96.
QUICK_POLICY = dict(down_dims=(16, 32), n_groups=4, step_embed_dim=16, imu_dim=16, imu_heads=2, imu_ff=32,
                    imu_layers=1, imu_patch=8, vision_dim=16, vision_width=8, force_dim=16, fusion_dim=16,
                    fusion_heads=2, obs_feature_dim=32, imu_window=146, num_inference_steps=4)


@dataclass(frozen=True)
class Exp1DemoConfig:
    tasks: tuple[str, ...] = TASKS
    episodes: int = 40  # the paper's demonstrations per task
    train_steps: int | None = None  # None: the cpu preset's default
    policy_overrides: dict = field(default_factory=lambda: dict(EXP1_POLICY))  # PolicyConfig fields over the cpu preset
    train_overrides: dict = field(default_factory=lambda: dict(EXP1_TRAIN))  # TrainConfig fields over the preset's
    tips_train_overrides: dict = field(default_factory=lambda: dict(EXP1_TRAIN_TIPS))  # and over those, for the tips
    protocol: Exp1Config = field(default_factory=lambda: Exp1Config().with_gripper_latch())  # task replaced per task
    controls: bool = True  # the IMU-zeroed TranTac policy, every row with an aid without it, the F/T noise sweep
    # record every search walking its rings from one side (collect --search-side 1) and
    # condition on the offset from the first touch (PolicyConfig.search_anchor, the task's spec)
    search_anchor: bool = False
    # mm: the demonstrations' commands wander this much in the air (collect --perturb, DART),
    # so the store shows the way back from where a policy drifts to
    perturb_mm: float = 3.0
    # the demonstrator's touch search: "grid" or "random" (collect --search-pattern)
    search_pattern: str = "grid"
    workers: int = 2
    seed: int = 0

    def __post_init__(self) -> None:
        if not self.tasks or set(self.tasks) - set(TASKS):
            raise ValueError(f"tasks must be a non-empty subset of {TASKS}")
        if self.episodes < 1 or self.workers < 1:
            raise ValueError("episodes and workers must be >= 1")
        from trantac.demonstrators.perturb import PerturbConfig

        PerturbConfig(std=self.perturb_mm * 1e-3)  # its bounds are the disturbance's own
        from trantac.demonstrators.insertion import InsertionDemoConfig

        InsertionDemoConfig(search_pattern=self.search_pattern)  # and the search's the demonstrator's


def quick_config() -> Exp1DemoConfig:
    """A few minutes on two cores: one task, 2 demonstrations, 20 training steps of a tiny
    network, 2 rollouts of 2 s per run. The numbers mean nothing; the chain runs end to end."""
    proto = Exp1Config(task="usb", rollouts=2, max_duration_s=2.0).with_gripper_latch()
    return Exp1DemoConfig(tasks=("usb",), episodes=2, train_steps=20, policy_overrides={**EXP1_POLICY, **QUICK_POLICY},
                          protocol=proto, workers=1)


def collect_stage(path: Path, collect: InsertionCollectConfig, progress: bool) -> dict:
    """Collect into `path` until it holds `collect.episodes` committed demonstrations."""
    from trantac.data.record_insertion import collect_insertion
    from trantac.evaluation.pipeline import committed_count

    have = committed_count(path)
    if have >= collect.episodes:
        return {"committed": 0, "already": have, "seconds": 0.0}
    stats = collect_insertion(path, dataclasses.replace(collect, episodes=collect.episodes - have), progress=progress)
    stats["already"] = have
    return stats


def trained(out: Path, steps: int | None) -> bool:
    """Whether out holds a finished training (its exported policy and log, at the steps asked)."""
    log = out / "train_log.json"
    if not (log.is_file() and (out / "config.json").is_file()):
        return False
    return steps is None or json.loads(log.read_text()).get("steps", 0) >= steps


def policy_config(variant: str, cfg: Exp1DemoConfig, task: str | None = None):
    """The PolicyConfig the demo trains for a variant (and, with the search anchor, a task)."""
    from trantac.policy.config import make_config

    overrides = dict(cfg.policy_overrides)
    if cfg.search_anchor:
        from trantac.sim.insertion.parts import get_task
        from trantac.sim.insertion.tasks import search_anchor

        if task is None:
            raise ValueError("a search anchor is a task's: pass the task")
        overrides["search_anchor"] = search_anchor(get_task(task))
    return make_config(variant, "cpu", grasping=True, **overrides)


def train_stage(data: Path, out: Path, variant: str, cfg: Exp1DemoConfig, progress: bool,
                task: str | None = None) -> Path:
    if trained(out, cfg.train_steps):
        return out
    from trantac.data import WindowDataset
    from trantac.training import TrainConfig, Trainer, preset_settings

    pcfg = policy_config(variant, cfg, task)
    ds = WindowDataset.for_policy(data, pcfg, images=pcfg.uses_vision)
    tset = {**preset_settings("cpu", pcfg), **cfg.train_overrides,
            **(cfg.tips_train_overrides if pcfg.uses_imu else {})}
    if cfg.train_steps is not None:
        tset["steps"] = cfg.train_steps
    return Trainer(pcfg, TrainConfig(seed=cfg.seed, progress=progress, **tset), ds, out).train()


def protocol_runs(cfg: Exp1DemoConfig, task: str, policies: dict[str, Path]) -> list:
    """The runs of one task: each variant as trained with its aids; with controls, the
    TranTac policy with its IMU zeroed, and every row that has an aid without it."""
    from trantac.evaluation.exp1_run import Exp1Run, run_name
    from trantac.evaluation.exp2 import PretrainedPolicy
    from trantac.policy.config import VARIANTS as POLICY_VARIANTS

    base = dataclasses.replace(cfg.protocol, task=task)
    runs = []
    for variant, path in policies.items():
        cfgs = [base]
        if cfg.controls:
            senses = POLICY_VARIANTS[variant]
            cfgs += [dataclasses.replace(base, aids=False)] if base.has_aids(senses["imu"], senses["force"]) else []
            cfgs += [base.with_imu_zeroed()] if variant == "trantac" else []
            cfgs += [dataclasses.replace(base, ft_noise_scale=k) for k in FT_NOISE_SWEEP] if variant == "vision_force" else []
        runs += [Exp1Run(run_name(variant, c), PretrainedPolicy(str(path)), c) for c in cfgs]
    return runs


class _Inline:
    """An executor that runs each job as it is submitted (one worker: everything in turn,
    with the stages' own progress bars)."""

    def submit(self, fn, *args):
        from concurrent.futures import Future

        f = Future()
        try:
            f.set_result(fn(*args))
        except BaseException as exc:  # handed to whoever reads the result, as a pool would
            f.set_exception(exc)
        return f

    def shutdown(self, wait: bool = True, cancel_futures: bool = False) -> None:
        pass


def _timed(fn, *args):
    t = time.perf_counter()
    return fn(*args), time.perf_counter() - t


def _collect_job(path: Path, task: str, cfg: Exp1DemoConfig, progress: bool) -> dict:
    from trantac.data.record_insertion import InsertionCollectConfig

    collect = InsertionCollectConfig(task=task, episodes=cfg.episodes, images=True, base_seed=cfg.seed,
                                     search_side=1.0 if cfg.search_anchor else 0.0, perturb_mm=cfg.perturb_mm,
                                     search_pattern=cfg.search_pattern)
    return collect_stage(path, collect, progress)


def _eval_job(name: str, policy_path: str, run_cfg, out: Path, progress: bool) -> str:
    from trantac.evaluation.exp1_run import Exp1Run, evaluate_exp1_run
    from trantac.evaluation.exp2 import PretrainedPolicy

    return evaluate_exp1_run(Exp1Run(name, PretrainedPolicy(policy_path), run_cfg), out, 1, progress)[2]


def _jobs_per_task(cfg: Exp1DemoConfig) -> int:
    """collect + a training per variant + its protocol runs (their policies load lazily)."""
    return 1 + len(VARIANTS) + len(protocol_runs(cfg, cfg.tasks[0], {v: Path(v) for v in VARIANTS}))


def run_exp1_demo(out_dir: str | Path, cfg: Exp1DemoConfig, progress: bool = True, echo=print) -> dict:
    """Every stage of every task; returns (and writes) results.json.

    With `cfg.workers` > 1 the stages are jobs on that many single-threaded processes, each
    started as soon as what it needs exists: a task's trainings after its collection, a
    variant's evaluations after its training, so a core that finishes early takes the next
    job rather than waiting for the slowest training (a one-core job's progress bar is off;
    one line per finished job instead). One worker runs everything in turn in this process.
    `times_s` holds each job's own duration and the whole run's wall time."""
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    from tqdm import tqdm

    from trantac.evaluation.exp1_run import combine_exp1, finished_runs

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    parallel = cfg.workers > 1
    inner = progress and not parallel  # two processes' bars would overwrite each other
    bar = tqdm(total=_jobs_per_task(cfg) * len(cfg.tasks), desc="exp1 demo", unit="job",
               disable=not (progress and parallel))
    say = bar.write if progress and parallel else echo
    times: dict[str, float] = {f"{task}_eval_s": 0.0 for task in cfg.tasks}  # each task's evaluations, summed
    t_all = time.perf_counter()
    pool = (ProcessPoolExecutor(cfg.workers, mp_context=mp.get_context("spawn"), initializer=one_thread_worker)
            if parallel else _Inline())
    pending: dict = {}

    def submit(key: tuple, fn, *args) -> None:
        pending[pool.submit(_timed, fn, *args)] = key

    def tag(task: str) -> str:
        return f"[{cfg.tasks.index(task) + 1}/{len(cfg.tasks)} {task}]"

    try:
        for task in cfg.tasks:
            say(f"{tag(task)} collecting {cfg.episodes} demonstrations with images")
            submit(("collect", task), _collect_job, out / task / "demos.zarr", task, cfg, inner)
        while pending:
            finished, _ = wait(list(pending), return_when=FIRST_COMPLETED)
            for f in [f for f in pending if f in finished]:  # in the order they were submitted
                kind, task, *rest = pending.pop(f)
                result, seconds = f.result()
                bar.update(1)
                if kind == "collect":
                    times[f"{task}_collect_s"] = seconds
                    say(f"{tag(task)}   {result.get('already', 0)} kept, {result.get('committed', 0)} recorded "
                        f"({seconds:.0f} s)")
                    for variant in VARIANTS:
                        say(f"{tag(task)} training {variant}")
                        submit(("train", task, variant), train_stage, out / task / "demos.zarr", out / task / variant,
                               variant, cfg, inner, task)
                elif kind == "train":
                    variant = rest[0]
                    times[f"{task}_train_{variant}_s"] = seconds
                    say(f"{tag(task)}   {variant} trained ({seconds:.0f} s); evaluating it")
                    for run in protocol_runs(cfg, task, {variant: result}):
                        if (out / "eval" / f"{run.name}.json").is_file():
                            say(f"      {run.name}: done before, kept")
                            bar.update(1)
                            continue
                        submit(("eval", task, run.name), _eval_job, run.name, str(result), run.cfg, out / "eval",
                               inner)
                else:
                    times[f"{task}_eval_{rest[0]}_s"] = seconds
                    times[f"{task}_eval_s"] += seconds
                    say(result)
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)  # every finished stage is on disk: a rerun resumes
        raise
    pool.shutdown()
    bar.close()
    times["total_s"] = time.perf_counter() - t_all
    table = combine_exp1(out / "eval")
    done = finished_runs(out / "eval")
    results = {"config": dataclasses.asdict(cfg), "times_s": times,
               "runs": {k: s for k, (s, _) in done.items()}, "rows": {k: m["row"] for k, (_, m) in done.items()},
               "max_contact_force_n": max(s["max_contact_force_n"] for s, _ in done.values()),
               "complete_protocol": cfg.protocol.rollouts >= ROLLOUTS and set(cfg.tasks) == set(TASKS)}
    write_json(results, out / "results.json")
    echo("")
    echo(table)
    if cfg.protocol.rollouts < ROLLOUTS:
        echo("(reduced protocol: these numbers are a smoke test, not Experiment 1)")
    elif not results["complete_protocol"]:
        echo(f"(the protocol on {len(cfg.tasks)} of the {len(TASKS)} tasks: the average is theirs alone)")
    echo(f"largest contact force over every control tick of every rollout: {results['max_contact_force_n']:.2f} N")
    echo(f"total {times['total_s'] / 60:.1f} min on {cfg.workers} worker(s); wrote {out / 'results.json'} and "
         f"{out / 'eval'}/")
    return results
