"""Experiment 2 with its touch controls, as one call used by `trantac eval` and `trantac demo`.

Runs: the policy as trained ("tactile"), the same policy with the IMU inputs zeroed at test
time ("IMU zeroed"), and optionally a policy trained without tactile input ("proprio").
Each run writes <name>.csv/.json; the combined table, JSON and plot go beside them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from trantac.evaluation.exp2 import PretrainedPolicy, SimWorldFactory, run_exp2
from trantac.evaluation.protocol import Exp2Config
from trantac.evaluation.report import format_table, plot, save_run, write_json
from trantac.provenance import provenance


@dataclass(frozen=True)
class EvalRun:
    name: str  # file stem and label
    policy: PretrainedPolicy
    cfg: Exp2Config


def evaluate_run(run: EvalRun, out_dir: str | Path, workers: int = 1, progress: bool = True,
                 render: bool | None = None) -> tuple[dict, dict, str]:
    """Run one EvalRun and write its <name>.csv/.json; returns (summary, meta, table text).
    Safe to call in a worker process (the demo evaluates the proprio control there while
    the tactile policy is still training): nothing is printed, the caller echoes the table."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    desc = run.policy.describe()
    need_render = desc["variant"] in ("trantac", "vision", "vision_force") if render is None else render
    res, wall = run_exp2(run.cfg, run.policy, SimWorldFactory(render=need_render), workers=workers,
                         progress=progress, desc=run.name)
    meta = {"policy": desc, "wall_s": wall, "workers": workers, "config": _cfg_dict(run.cfg), **provenance()}
    summary = save_run(res, out, run.name, meta)
    zeroed = ", IMU zeroed" if run.cfg.loop.zero_imu_readings else ""
    table = format_table(summary, title=f"Experiment 2: {run.name} ({desc['variant']}{zeroed}), "
                         f"{len(res)} rollouts, {wall:.0f} s")
    return summary, meta, table


def combine(done: dict[str, tuple[dict, dict]], out_dir: str | Path) -> dict:
    """The combined plot and exp2_all.json of finished runs {name: (summary, meta)}, in
    the order given; returns {name: summary}."""
    out = Path(out_dir)
    summaries = {k: v[0] for k, v in done.items()}
    plot(summaries, out / "exp2.png", title="Experiment 2 (simulated) vs paper Table III")
    combined = {"runs": {k: {"meta": m, "summary": s} for k, (s, m) in done.items()},
                "max_contact_force_n": max(s["max_contact_force_n"] for s in summaries.values())}
    write_json(combined, out / "exp2_all.json")
    return summaries


def evaluate_runs(runs: list[EvalRun], out_dir: str | Path, workers: int = 1, progress: bool = True,
                  render: bool | None = None, echo=print) -> dict[str, tuple[dict, dict]]:
    """Run each EvalRun, echo its table as it finishes, write its files; returns
    {name: (summary, meta)} for `combine` (which the demo delays until its control's run,
    evaluated in another process, is back)."""
    done = {}
    for run in runs:
        summary, meta, table = evaluate_run(run, out_dir, workers, progress, render)
        done[run.name] = (summary, meta)
        echo(table)
        echo("")
    return done


def evaluate(runs: list[EvalRun], out_dir: str | Path, workers: int = 1, progress: bool = True,
             render: bool | None = None, echo=print) -> dict:
    """Run each EvalRun, print its table, write files and the joint plot; returns {name: summary}."""
    return combine(evaluate_runs(runs, out_dir, workers, progress, render, echo), out_dir)


def _cfg_dict(cfg: Exp2Config) -> dict:
    d = dataclasses.asdict(cfg)
    return d


def standard_runs(policy: str, cfg: Exp2Config, controls: bool = True, proprio: str | None = None,
                  control_cfg: Exp2Config | None = None, steps: int | None = None) -> list[EvalRun]:
    """The policy, and with controls its IMU-zeroed twin and (if given) a proprio policy."""
    runs = [EvalRun("tactile", PretrainedPolicy(policy, num_inference_steps=steps), cfg)]
    ccfg = control_cfg or cfg
    if controls:
        runs.append(EvalRun("imu_zeroed", PretrainedPolicy(policy, num_inference_steps=steps), ccfg.with_imu_zeroed()))
    if proprio:
        runs.append(EvalRun("proprio", PretrainedPolicy(proprio, num_inference_steps=steps), ccfg))
    return runs
