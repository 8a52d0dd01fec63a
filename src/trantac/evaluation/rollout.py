"""One closed-loop rollout of a policy in the simulated world, with its outcome.

The outcome is read from the world's privileged state (success = the object's bottom
inside the opening and at least `success_depth` deep), never from the policy.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from trantac.evaluation.protocol import Exp2Config, RolloutSpec
from trantac.runtime.backends import sim_backend
from trantac.runtime.loop import ControlLoop
from trantac.runtime.scheduler import PolicyLike


@dataclass
class RolloutResult:
    object: str
    delta_mm: float
    direction: str
    rep: int
    seed: int
    success: bool
    time_s: float  # simulated time until success (or the whole rollout)
    max_contact_force_n: float  # object-board contact force, largest over control ticks
    max_wrist_force_n: float  # what the admittance saw (wrist F/T magnitude)
    final_depth_m: float
    final_lateral_error_m: float  # object bottom to slot centre, in the board plane
    policy_calls: int
    inference_mean_s: float
    hold_ticks: int
    rejected_chunks: int
    tilt_guard_ticks: int = 0  # control ticks the tilt guard acted on (runtime/tilt.py)
    max_tilt_mrad: float = 0.0  # largest tilt of the held object the tips measured
    settle_ticks: int = 0  # control ticks held still after the first touch (runtime/settle.py)

    def row(self) -> dict:
        return dataclasses.asdict(self)


def uses_vision(policy: PolicyLike) -> bool:
    cfg = getattr(policy, "config", None)
    return bool(getattr(cfg, "uses_vision", False))


def _contact_force(world) -> float:
    fn = getattr(world, "contact_force", None)
    return float(fn()) if callable(fn) else float(world.privileged()["contact_force"])


def run_rollout(world, policy: PolicyLike, spec: RolloutSpec, cfg: Exp2Config,
                on_tick: Callable[[float, ControlLoop], None] | None = None) -> RolloutResult:
    """Reset `world` for `spec`, run the control loop until success or timeout.
    on_tick(t, loop), if given, runs after every control tick (traces, diagnostics)."""
    world.reset(seed=spec.seed, object=spec.object, delta_mm=spec.delta_mm, direction=spec.direction)
    if hasattr(policy, "seed"):
        policy.seed = spec.seed  # the diffusion sampler's noise is part of the rollout's seed
    loop_cfg = cfg.loop.for_policy(policy)  # the IMU window the policy was trained on
    be = sim_backend(world, camera=uses_vision(policy))
    # Hold still for one IMU window so the first observation is complete.
    be.robot.wait_until(world.time + loop_cfg.imu_window * world.imu_dt)
    priv0 = world.privileged()
    grasp = float(world.gripper_command()) if hasattr(world, "gripper_command") else 0.0
    if cfg.hold_grasp:
        s = loop_cfg.safety
        loop_cfg = dataclasses.replace(
            loop_cfg, safety=dataclasses.replace(s, gripper_min_m=max(grasp - 1e-6, 0.0), gripper_max_m=grasp + 1e-6)
        )
    loop = ControlLoop(be.robot, policy, be.tactile, be.camera, loop_cfg)
    peak = [0.0]

    def tick(t: float, lp: ControlLoop) -> None:
        peak[0] = max(peak[0], _contact_force(world))
        if on_tick is not None:
            on_tick(t, lp)

    t_start = world.time
    stats = loop.run(
        cfg.max_duration_s,
        gripper_width=grasp,
        workspace_reference=np.asarray(priv0["slot_pos"], dtype=float),
        stop=lambda t: bool(world.privileged()["success"]),
        on_tick=tick,
    )
    priv = world.privileged()
    lateral = np.asarray(priv["slot_pos"], float)[:2] - np.asarray(priv["object_bottom"], float)[:2]
    summ = stats.summary()
    return RolloutResult(
        object=spec.object, delta_mm=spec.delta_mm, direction=spec.direction, rep=spec.rep, seed=spec.seed,
        success=bool(priv["success"]), time_s=float(world.time - t_start),
        max_contact_force_n=float(peak[0]), max_wrist_force_n=float(stats.max_force_n),
        final_depth_m=float(priv["depth"]), final_lateral_error_m=float(np.linalg.norm(lateral)),
        policy_calls=stats.policy_calls, inference_mean_s=summ["inference_mean_s"],
        hold_ticks=stats.hold_ticks, rejected_chunks=stats.rejected_chunks,
        tilt_guard_ticks=stats.tilt_guard_ticks, max_tilt_mrad=1e3 * stats.max_tilt_rad,
        settle_ticks=stats.settle_ticks,
    )
