"""Experiment 1 runs, as one call used by `trantac eval exp1` and `trantac demo --experiment 1`:
a policy on one task's protocol, written as <name>.csv/.json, and the combined Table II,
JSON and plot of several runs."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

from trantac.evaluation.exp1_protocol import Exp1Config
from trantac.evaluation.exp1_report import format_run, format_table_ii, plot_exp1, save_exp1_run
from trantac.evaluation.exp1_rollout import run_exp1_rollout
from trantac.evaluation.exp2 import PretrainedPolicy, run_pool
from trantac.provenance import provenance
from trantac.evaluation.report import write_json


@dataclass(frozen=True)
class InsertionEnvFactory:
    """Factory of one task's Experiment 1 env (the world the demonstrations were recorded
    in), rendering at the policy's image size. `ft_noise_scale` multiplies the wrist F/T
    sensor's noise: the named sensor model's (noise, offset and drift) when the world has
    one, else the world's white noise."""

    task: str
    render: bool = True
    image_hw: tuple[int, int] = (96, 96)
    clearance: float = 0.25e-3
    ft_noise_scale: float = 1.0
    ft_sensor: str | None = None  # None: the env's default

    def __call__(self):
        import trantac.sim  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
        from trantac.sim.config import WorldConfig
        from trantac.sim.insertion.env import InsertionEnv

        over = {"task": self.task, "render": self.render, "clearance": self.clearance,
                "image_height": int(self.image_hw[0]), "image_width": int(self.image_hw[1])}
        if self.ft_sensor is not None:
            over["ft_sensor"] = self.ft_sensor
        base = WorldConfig()
        over.update(ft_noise_force=base.ft_noise_force * self.ft_noise_scale,
                    ft_noise_torque=base.ft_noise_torque * self.ft_noise_scale)
        env = InsertionEnv(**over)
        world = env.unwrapped.world
        if world.ft_model is not None and self.ft_noise_scale != 1.0:
            from trantac.sim.ft_sensor import FTSensorModel

            world.ft_model = FTSensorModel(world.ft_model.spec, noise_scale=self.ft_noise_scale)
        return env


@dataclass(frozen=True)
class Exp1Run:
    name: str  # file stem and label
    policy: PretrainedPolicy
    cfg: Exp1Config


def run_name(variant: str, cfg: Exp1Config) -> str:
    """<variant>_<task>, with _imu_zeroed, _no_aids or _tilt_guard (turned on), _latch,
    _ft<K>, _<H>hz (calls per second other than 12) and _no_torsion_limit where they apply."""
    name = f"{variant}_{cfg.task}"
    if cfg.imu_zeroed:
        name += "_imu_zeroed"
    if not cfg.aids:
        name += "_no_aids"
    elif cfg.loop.tilt_guard.enabled and not cfg.imu_zeroed:
        name += "_tilt_guard"
    if cfg.loop.gripper_latch.enabled:
        name += "_latch"
    if cfg.ft_noise_scale != 1.0:
        name += f"_ft{cfg.ft_noise_scale:g}"
    if cfg.loop.policy_hz != 12.0:
        name += f"_{cfg.loop.policy_hz:g}hz"
    if not cfg.loop.torsion.enabled:
        name += "_no_torsion_limit"
    return name


def row_label(variant: str, cfg: Exp1Config) -> str:
    """The Table II row of a run: the variant, with a suffix for a control or an ablation."""
    guard = cfg.aids and cfg.loop.tilt_guard.enabled and not cfg.imu_zeroed
    tags = [t for t, on in (("imu_zeroed", cfg.imu_zeroed), ("no_aids", not cfg.aids), ("tilt guard", guard),
                            ("gripper latch", cfg.loop.gripper_latch.enabled),
                            (f"ft x{cfg.ft_noise_scale:g}", cfg.ft_noise_scale != 1.0),
                            (f"{cfg.loop.policy_hz:g} Hz", cfg.loop.policy_hz != 12.0),
                            ("no torsion limit", not cfg.loop.torsion.enabled)) if on]
    return variant + ("/" + ", ".join(tags) if tags else "")


def evaluate_exp1_run(run: Exp1Run, out_dir: str | Path, workers: int = 1,
                      progress: bool = True) -> tuple[dict, dict, str]:
    """Run one Exp1Run and write its <name>.csv/.json; returns (summary, meta, text)."""
    from trantac.policy.policy_dir import load_config

    pcfg = load_config(run.policy.path)
    if run.cfg.imu_zeroed and not pcfg.uses_imu:
        raise ValueError(f"--imu-zeroed needs a policy that reads the tips; {pcfg.variant!r} does not")
    world = InsertionEnvFactory(run.cfg.task, render=pcfg.uses_vision, image_hw=tuple(pcfg.image_shape[1:]),
                                clearance=run.cfg.clearance, ft_noise_scale=run.cfg.ft_noise_scale)
    res, wall = run_pool(run.cfg.specs(), run_exp1_rollout, run.cfg, run.policy, world, workers, progress,
                         desc=run.name)
    # the loop the rollouts ran with: the row's aids and the policy's own IMU window
    # (run_exp1_rollout adjusts both; cfg.loop is the protocol's base)
    loop = run.cfg.loop_for(pcfg.uses_imu, pcfg.uses_force).for_policy(SimpleNamespace(config=pcfg))
    meta = {"policy": run.policy.describe(), "row": row_label(pcfg.variant, run.cfg), "wall_s": wall,
            "workers": workers, "config": dataclasses.asdict(run.cfg), "loop": dataclasses.asdict(loop),
            "world": dataclasses.asdict(world),
            "aids_used": {"tilt_guard": loop.tilt_guard.enabled, "settle": loop.settle.enabled,
                          "gripper_latch": loop.gripper_latch.enabled},
            **provenance()}
    summary = save_exp1_run(res, out_dir, run.name, meta)
    return summary, meta, format_run(run.name, pcfg.variant, run.cfg.task, summary, wall)


def finished_runs(out_dir: str | Path) -> dict[str, tuple[dict, dict]]:
    """Every Experiment 1 run written under out_dir: {name: (summary, meta)}."""
    import json

    done = {}
    for path in sorted(Path(out_dir).glob("*.json")):
        if path.name == "exp1_all.json":
            continue
        data = json.loads(path.read_text())
        if isinstance(data, dict) and "row" in data.get("meta", {}) and "summary" in data:
            done[path.stem] = (data["summary"], data["meta"])
    return done


def combine_exp1(out_dir: str | Path, done: dict[str, tuple[dict, dict]] | None = None) -> str:
    """exp1_all.json, exp1.png and the Table II text of the finished runs {name: (summary,
    meta)} (default: every run under out_dir, so the table grows task by task)."""
    out = Path(out_dir)
    done = finished_runs(out) if done is None else done
    if not done:
        raise ValueError(f"no Experiment 1 runs under {out}")
    cells = {(m["row"], m["config"]["task"]): s for s, m in done.values()}
    plot_exp1(cells, out / "exp1.png", title="Experiment 1 (sim) vs paper Table II")
    write_json({"runs": {k: {"meta": m, "summary": s} for k, (s, m) in done.items()},
                "max_contact_force_n": max(s["max_contact_force_n"] for s, _ in done.values()),
                **provenance()}, out / "exp1_all.json")
    return format_table_ii(cells)
