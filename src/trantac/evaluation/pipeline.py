"""`trantac demo`: the whole pipeline in one call, through the packages' Python APIs.

    collect N scripted demonstrations on prism40 (trantac.data.record.collect)
 -> train the `tactile` policy with the cpu preset (trantac.training.Trainer)
 -> [optionally train the `proprio` control: ee pose only, no touch; with 2 workers it
    trains in a second process and runs its own Experiment 2 there, one worker, while
    the tactile policy is still training]
 -> Experiment 2 on all objects, plus the IMU-zeroed control (trantac.evaluation)
 -> the paper's table beside ours, results.json (with the largest contact force).

Every stage resumes: a store that already holds N episodes is not collected again, and
a training run that finished is not repeated (the trainer resumes from checkpoints).
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass
from pathlib import Path

from trantac.evaluation.protocol import OBJECTS, Exp2Config
from trantac.evaluation.report import write_json
from trantac.evaluation.run import EvalRun, combine, evaluate_run, evaluate_runs
from trantac.runtime import LoopConfig
from trantac.sensing.timing import IMU_WINDOW

# Experiment 2 goals, success in %: at least this on the trained prism40 and as the mean
# over the unseen objects (the paper's tactile-only policy: 87.5 % and ~70 %), at most this
# for each touch control (IMU zeroed, proprio policy), so that touch is what inserts.
GOALS = {"trained_min": 90.0, "unseen_min": 75.0, "controls_max": 35.0}


@dataclass(frozen=True)
class DemoConfig:
    episodes: int = 40  # the paper's 40 demonstrations, 10 per slot edge
    train_steps: int | None = None  # None: the cpu preset's default
    train_batch_size: int | None = None  # None: the cpu preset's default
    exp2: Exp2Config = dataclasses.field(default_factory=Exp2Config)
    controls: str = "zeroed"  # "none", "zeroed" (IMU zeroed at test time), "all" (+ proprio policy)
    control_exp2: Exp2Config | None = None  # protocol of the controls (default: exp2's)
    workers: int = 2
    seed: int = 0
    policy_overrides: dict = dataclasses.field(default_factory=dict)  # PolicyConfig fields over the cpu preset

    def __post_init__(self) -> None:
        if self.episodes < 1:
            raise ValueError("episodes must be >= 1")
        if self.controls not in ("none", "zeroed", "all"):
            raise ValueError("controls must be 'none', 'zeroed' or 'all'")
        if self.workers < 1:
            raise ValueError("workers must be >= 1")


# The quick run's policy: the cpu preset with a one-frame IMU window.
QUICK_POLICY = dict(imu_window=IMU_WINDOW, imu_patch=20)


def quick_config() -> DemoConfig:
    """A few minutes: 8 demos, a short training, 4 + 4 rollouts. Numbers are not meaningful;
    it shows (and CI checks) that the chain runs end to end."""
    exp2 = Exp2Config(objects=("prism40",), deltas_mm=(1.0,), rollouts_per_cell=1, max_duration_s=3.0)
    # 400 steps: a policy trained for fewer (250 with the touch loss and the mirror
    # augmentation) does not yet descend to the board within the 3 s rollouts, so the
    # chain past the touch would not be exercised. A one-frame IMU window and a batch of
    # 16: each step costs half of the cpu preset's (five-frame window, batch 64).
    return DemoConfig(episodes=8, train_steps=400, train_batch_size=16, exp2=exp2, controls="zeroed",
                      workers=1, policy_overrides=QUICK_POLICY)


def full_config(workers: int = 2, controls: str = "all") -> DemoConfig:
    """The full Experiment 2: 40 demos, cpu preset, all 8 objects x 24 rollouts; both touch
    controls (IMU zeroed at test time, and the proprio policy, trained beside the tactile
    one) on every object with one rollout per cell (12 per object) to stay within 30 minutes."""
    ctrl = Exp2Config(rollouts_per_cell=1)
    return DemoConfig(workers=workers, controls=controls, control_exp2=ctrl)


def committed_count(path: Path) -> int:
    """Episodes already committed to the store at path (0 if there is none yet): what a
    rerun of a collection stage does not record again."""
    from trantac.data.writer import EpisodeStore

    if not path.exists():
        return 0
    with EpisodeStore(path) as store:
        return len(store.committed())


def collect_stage(path: Path, n: int, seed: int, progress: bool) -> dict:
    from trantac.data.record import CollectConfig, collect

    have = committed_count(path)
    if have >= n:
        return {"committed": 0, "already": have, "seconds": 0.0}
    ccfg = CollectConfig(object="prism40", episodes=n - have, images=False, base_seed=seed)
    stats = collect(path, ccfg, progress=progress)
    stats["already"] = have
    stats["yaw_misalignment_rad"] = ccfg.yaw_misalignment
    return stats


def train_stage(data: Path, out: Path, variant: str, settings: dict, seed: int, overrides: dict,
                progress: bool) -> Path:
    """Train one variant at the cpu preset with `overrides` (PolicyConfig fields) and
    `settings` (TrainConfig fields) over it."""
    from trantac.data import WindowDataset
    from trantac.policy.config import make_config
    from trantac.training import TrainConfig, Trainer, preset_settings

    pcfg = make_config(variant, "cpu", **overrides)
    ds = WindowDataset.for_policy(data, pcfg, images=False)
    tset = {**preset_settings("cpu", pcfg), **settings}
    tcfg = TrainConfig(seed=seed, progress=progress, **tset)
    return Trainer(pcfg, tcfg, ds, out).train()


def control_stage(data: Path, out: Path, variant: str, settings: dict, seed: int, overrides: dict,
                  progress: bool, exp2: Exp2Config, exp2_dir: Path) -> tuple[Path, dict, dict, str, dict]:
    """Train a control policy, then run its Experiment 2 with one worker (in a worker
    process beside the tactile training); returns (path, summary, meta, table, times)."""
    from trantac.evaluation.exp2 import PretrainedPolicy

    t = time.perf_counter()
    path = train_stage(data, out, variant, settings, seed, overrides, progress)
    t_train = time.perf_counter() - t
    summary, meta, table = evaluate_run(EvalRun(variant, PretrainedPolicy(str(path)), exp2), exp2_dir, 1, False)
    return path, summary, meta, table, {f"{variant}_train_s": t_train, f"{variant}_exp2_s": time.perf_counter() - t - t_train}


def _main_runs(cfg: DemoConfig, tactile: Path, ccfg: Exp2Config) -> list[EvalRun]:
    """The tactile policy's Experiment 2 and, if asked for, its IMU-zeroed twin."""
    from trantac.evaluation.exp2 import PretrainedPolicy

    runs = [EvalRun("tactile", PretrainedPolicy(str(tactile)), cfg.exp2)]
    if cfg.controls in ("zeroed", "all"):
        runs.append(EvalRun("imu_zeroed", PretrainedPolicy(str(tactile)), ccfg.with_imu_zeroed()))
    return runs


def run_demo(out_dir: str | Path, cfg: DemoConfig, progress: bool = True, echo=print) -> dict:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t_all = time.perf_counter()
    times = {}

    t = time.perf_counter()
    echo(f"[1/4] collecting {cfg.episodes} scripted demonstrations on prism40")
    cstats = collect_stage(out / "demos.zarr", cfg.episodes, cfg.seed, progress)
    times["collect_s"] = time.perf_counter() - t

    echo("[2/4] training the tactile policy (cpu preset)")
    variants = ("tactile", "proprio") if cfg.controls == "all" else ("tactile",)
    parallel = len(variants) > 1 and cfg.workers > 1
    if len(variants) > 1:
        echo("      and the proprio control (ee pose only, no touch)" +
             (" beside it, then the control's Experiment 2 on that core" if parallel else " after it"))
    # two progress bars from two processes would overwrite each other: the control's is off
    settings = {k: v for k, v in (("steps", cfg.train_steps), ("batch_size", cfg.train_batch_size)) if v is not None}
    args = {v: (out / "demos.zarr", out / v, v, settings, cfg.seed, dict(cfg.policy_overrides),
                progress and (v == "tactile" or not parallel))
            for v in variants}
    stages = _train_beside_then_evaluate if parallel else _train_then_evaluate
    done, t = stages(cfg, out, args, progress, echo, times)
    summaries = combine(done, out / "exp2")
    times["exp2_s"] = time.perf_counter() - t
    times["total_s"] = time.perf_counter() - t_all

    echo("[4/4] results")
    results = _results(cfg, cstats, summaries, times)
    write_json(results, out / "results.json")
    echo(_goal_lines(results))
    echo(f"total {times['total_s'] / 60:.1f} min (collect {times['collect_s']:.0f} s, train {times['train_s']:.0f} s, "
         f"exp2 {times['exp2_s']:.0f} s); wrote {out / 'results.json'} and {out / 'exp2'}/")
    return results


def _train_then_evaluate(cfg: DemoConfig, out: Path, args: dict, progress: bool, echo,
                         times: dict) -> tuple[dict, float]:
    """Train every variant in turn, then run all Experiment 2s; -> ({run: (summary, meta)},
    the time Experiment 2 began). Records times["train_s"]."""
    from trantac.evaluation.exp2 import PretrainedPolicy

    t = time.perf_counter()
    paths = {v: train_stage(*a) for v, a in args.items()}
    times["train_s"] = time.perf_counter() - t
    t = time.perf_counter()
    echo("[3/4] Experiment 2")
    ccfg = cfg.control_exp2 or cfg.exp2
    runs = _main_runs(cfg, paths["tactile"], ccfg)
    if "proprio" in paths:
        runs.append(EvalRun("proprio", PretrainedPolicy(str(paths["proprio"])), ccfg))
    return evaluate_runs(runs, out / "exp2", cfg.workers, progress, echo=echo), t


def _train_beside_then_evaluate(cfg: DemoConfig, out: Path, args: dict, progress: bool, echo,
                                times: dict) -> tuple[dict, float]:
    """As _train_then_evaluate, with the proprio control in a second process.

    Each trainer runs on one core (TrainConfig.num_threads). The proprio control trains
    about 3x faster than the tactile policy (no IMU encoder), so its process then runs the
    control's Experiment 2 (one worker) on the core that would otherwise sit idle until the
    tactile policy is done (-170 s of the full demo's 30 min)."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    t = time.perf_counter()
    ccfg = cfg.control_exp2 or cfg.exp2
    from trantac.evaluation.workers import die_with_parent

    with ProcessPoolExecutor(2, mp_context=mp.get_context("spawn"), initializer=die_with_parent) as pool:
        control = pool.submit(control_stage, *args["proprio"], ccfg, out / "exp2")
        tactile = pool.submit(train_stage, *args["tactile"]).result()
        times["train_s"] = time.perf_counter() - t
        t = time.perf_counter()
        echo("[3/4] Experiment 2")
        done = evaluate_runs(_main_runs(cfg, tactile, ccfg), out / "exp2", cfg.workers, progress, echo=echo)
        _, p_summary, p_meta, p_table, p_times = control.result()
    done["proprio"] = (p_summary, p_meta)
    echo(p_table + "\n")
    times.update(p_times)
    return done, t


def _results(cfg: DemoConfig, cstats: dict, summaries: dict, times: dict) -> dict:
    main = summaries["tactile"]
    controls = {k: v["success_rate"] for k, v in summaries.items() if k != "tactile"}
    goals = {
        "trained_prism40": {"ours": main["trained_average"], "goal": f">= {GOALS['trained_min']}",
                            "met": main["trained_average"] is not None and main["trained_average"] >= GOALS["trained_min"]},
        "unseen_average": {"ours": main["unseen_average"], "goal": f">= {GOALS['unseen_min']}",
                           "met": main["unseen_average"] is not None and main["unseen_average"] >= GOALS["unseen_min"]},
        "controls": {"ours": controls, "goal": f"<= {GOALS['controls_max']}",
                     "met": all(v <= GOALS["controls_max"] for v in controls.values()) if controls else None},
        "force_limit": {"ours": max(s["max_contact_force_n"] for s in summaries.values()),
                        "goal": f"<= {1.1 * cfg.exp2.loop.admittance.force_limit_n:.2f} N",
                        "met": max(s["max_contact_force_n"] for s in summaries.values())
                        <= 1.1 * cfg.exp2.loop.admittance.force_limit_n},
    }
    return {
        "config": dataclasses.asdict(cfg),
        "collect": {k: v for k, v in cstats.items() if isinstance(v, (int, float))},
        "times_s": times,
        "runs": summaries,
        "max_contact_force_n": goals["force_limit"]["ours"],
        "goals": goals,
        "rollouts_over_limit": {k: v.get("rollouts_over_limit") for k, v in summaries.items()},
        "complete_protocol": set(cfg.exp2.objects) == set(OBJECTS) and cfg.exp2.rollouts_per_object == 24,
    }


def _goal_lines(results: dict) -> str:
    g = results["goals"]
    def fmt(name, v):
        if v is None:
            return "-"
        if isinstance(v, dict):
            return ", ".join(f"{k} {x:.1f}%" for k, x in v.items())
        return f"{v:.2f} N" if name == "force_limit" else f"{v:.1f}%"

    lines = ["Experiment 2 goals:"]
    for name, item in g.items():
        mark = {True: "met", False: "NOT met", None: "n/a"}[item["met"]]
        lines.append(f"  {name:16s} ours {fmt(name, item['ours'])}  goal {item['goal']}  -> {mark}")
    if not results["complete_protocol"]:
        lines.append("  (reduced protocol: these numbers are a smoke test, not Experiment 2)")
    return "\n".join(lines)


__all__ = ["DemoConfig", "LoopConfig", "full_config", "quick_config", "run_demo"]
