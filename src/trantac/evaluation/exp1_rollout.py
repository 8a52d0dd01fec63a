"""One closed-loop Experiment 1 rollout: grasp from the table, lift, carry, insert, run by
the same ControlLoop as Experiment 2 over the InsertionWorld, with the wrist camera in the
observation and the policy's gripper width passed through to the fingers.

The outcome comes from the world's privileged state only: success as the simulator
defines it, and for a failure where it ended (`classify_outcome`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from trantac.evaluation.exp1_protocol import Exp1Config, Exp1Spec
from trantac.runtime.backends import grasping_sim_backend
from trantac.runtime.loop import ControlLoop
from trantac.runtime.scheduler import PolicyLike

OUTCOMES = ("success", "entrance", "wedged", "dropped", "missed", "never_grasped")
# A failed rollout ends "at the entrance" when every prong's bottom is within this of its
# hole's centre in the board plane (the opening plus the rim's rounding and a slide's
# worth around it) and at most ENTRANCE_HEIGHT_M above the board's top face.
ENTRANCE_RADIUS_M = 5e-3
ENTRANCE_HEIGHT_M = 3e-3
# A failed rollout ends "wedged" when every prong is at least this far into its opening:
# deeper than a press on the rim reaches (the contact's 0.05-0.1 mm penetration at <= 5 N,
# the rim's 0.3 mm rounding). A bottom centre merely over the opening's outline (the usb
# shell 2.5 mm off along its 12 mm side) pressed 0.05 mm into the top face is at the entrance.
WEDGED_DEPTH_M = 1e-3


@dataclass
class Exp1RolloutResult:
    task: str
    rep: int
    seed: int
    success: bool
    outcome: str  # one of OUTCOMES
    final_stage: str  # the world's own stage name at the end
    time_s: float  # simulated time until success (or the whole rollout)
    max_contact_force_n: float  # object vs board/hub/lock, largest over control ticks
    max_wrist_force_n: float  # what the admittance saw (wrist F/T magnitude), largest over ticks
    ever_grasped: bool
    ever_lifted: bool
    final_depth_m: float
    final_lateral_error_m: float  # the farthest prong bottom from its hole's centre, board plane
    policy_calls: int
    inference_mean_s: float
    hold_ticks: int
    rejected_chunks: int
    tilt_guard_ticks: int
    max_tilt_mrad: float
    settle_ticks: int
    max_torsion_nm: float = 0.0  # the wrist's torsion about the tool's axis, largest over ticks
    torsion_ticks: int = 0  # control ticks the torsion limit turned the command (runtime/torsion.py)

    def row(self) -> dict:
        return dataclasses.asdict(self)


def lateral_error(priv: dict) -> float:
    """The largest distance (m) in the board plane from a prong's bottom to its hole."""
    return max(float(np.linalg.norm(np.asarray(b, float)[:2] - np.asarray(h["pos"], float)[:2]))
               for b, h in zip(priv["prong_bottoms"], priv["holes"]))


def classify_outcome(priv: dict, ever_grasped: bool) -> str:
    """Where a rollout ended, from the privileged state at its end: success; never grasped
    (the pads never held the object); dropped (held once, not now); wedged (every prong
    at least WEDGED_DEPTH_M into its opening, short of the success depth); at the entrance
    (on or just above the hole, not in); missed (held somewhere else)."""
    if priv["success"]:
        return "success"
    if not ever_grasped:
        return "never_grasped"
    if not priv["grasped"]:
        return "dropped"
    if priv["depth"] >= WEDGED_DEPTH_M and priv["inside_opening"]:
        return "wedged"
    if lateral_error(priv) <= ENTRANCE_RADIUS_M and priv["depth"] >= -ENTRANCE_HEIGHT_M:
        return "entrance"
    return "missed"


def policy_senses(policy: PolicyLike) -> tuple[bool, bool, bool]:
    """(vision, tips, wrist force) the policy observes; a policy without a config sees all."""
    cfg = getattr(policy, "config", None)
    if cfg is None:
        return True, True, True
    return bool(cfg.uses_vision), bool(cfg.uses_imu), bool(cfg.uses_force)


def _warm_up(policy: PolicyLike, loop: ControlLoop) -> None:
    """One call on the first observation before a policy's first rollout, as a robot's
    software does before it starts: the first call of a traced network also compiles it,
    which would be charged to the rollout's clock as a half-second stall."""
    if getattr(policy, "_warmed_up", False):
        return
    obs = loop.assembler.assemble(loop.robot.time())
    policy.reset()
    if obs is not None:
        policy.observe(obs.data)
        policy.predict_chunk()
    policy.reset()
    try:
        policy._warmed_up = True
    except AttributeError:
        pass


def run_exp1_rollout(env, policy: PolicyLike, spec: Exp1Spec, cfg: Exp1Config,
                     on_tick: Callable[[float, ControlLoop], None] | None = None,
                     on_imu: Callable[[object], None] | None = None) -> Exp1RolloutResult:
    """Reset the env on the spec's seed (the training distribution of starts) and run the
    loop until the simulator says success or the time is up. on_imu(batch) also receives
    every ImuBatch the physics produces, from the first window on (a recorder's stream)."""
    env.reset(seed=spec.seed)
    world = env.unwrapped.world
    if hasattr(policy, "seed"):
        policy.seed = spec.seed  # the diffusion sampler's noise is part of the rollout's seed
    vision, tips, force = policy_senses(policy)
    loop_cfg = cfg.loop_for(tips, force).for_policy(policy)
    be = grasping_sim_backend(world, camera=vision)
    if on_imu is not None:
        to_tactile = be.robot.on_imu

        def both(batch) -> None:
            to_tactile(batch)
            on_imu(batch)

        be.robot.on_imu = both
    be.robot.wait_until(world.time + loop_cfg.imu_window * world.imu_dt)  # a full first window
    priv0 = world.privileged()
    loop = ControlLoop(be.robot, policy, be.tactile, be.camera, loop_cfg)
    if loop_cfg.latency == "measured":
        _warm_up(policy, loop)
    seen = {"grasped": False, "lifted": False, "peak": 0.0}

    def stop(t: float) -> bool:  # once per frame: what the grasp did, and success
        p = world.privileged()
        seen["grasped"] |= bool(p["grasped"])
        seen["lifted"] |= bool(p["lifted"])
        return bool(p["success"])

    def tick(t: float, lp: ControlLoop) -> None:
        seen["peak"] = max(seen["peak"], float(world.contact_force()))
        if on_tick is not None:
            on_tick(t, lp)

    t_start = world.time
    stats = loop.run(cfg.max_duration_s, gripper_width=float(world.gripper_command()),
                     workspace_reference=np.asarray(priv0["hole_pos"], dtype=float), stop=stop, on_tick=tick)
    priv = world.privileged()
    seen["grasped"] |= bool(priv["grasped"])
    seen["lifted"] |= bool(priv["lifted"])
    summ = stats.summary()
    return Exp1RolloutResult(
        task=spec.task, rep=spec.rep, seed=spec.seed, success=bool(priv["success"]),
        outcome=classify_outcome(priv, seen["grasped"]), final_stage=str(priv["stage"]),
        time_s=float(world.time - t_start), max_contact_force_n=seen["peak"],
        max_wrist_force_n=float(stats.max_force_n), ever_grasped=seen["grasped"], ever_lifted=seen["lifted"],
        final_depth_m=float(priv["depth"]), final_lateral_error_m=lateral_error(priv),
        policy_calls=stats.policy_calls, inference_mean_s=summ["inference_mean_s"], hold_ticks=stats.hold_ticks,
        rejected_chunks=stats.rejected_chunks, tilt_guard_ticks=stats.tilt_guard_ticks,
        max_tilt_mrad=1e3 * stats.max_tilt_rad, settle_ticks=stats.settle_ticks,
        max_torsion_nm=float(stats.max_torsion_nm), torsion_ticks=stats.torsion_ticks,
    )
