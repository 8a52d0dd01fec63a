"""One demonstration in a simulated task (`trantac/SlotInsertion-v0` or an Experiment 1
task), driven by any agent with the demonstrator's interface (scripted or teleoperated),
frame by frame.

The recorder (`trantac.data.record`) and the demonstrator's own evaluation share this
loop, so what is measured is exactly what is recorded.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Protocol

import numpy as np

DIRECTIONS = ("+x", "-x", "+y", "-y")


class Agent(Protocol):
    done: bool
    events: list[dict]

    def reset(self, seed: int, obs: dict, priv: dict, frame_dt: float, width: float) -> None: ...

    def act(self, obs: dict, priv: dict, t: float) -> np.ndarray: ...


@dataclass
class Frame:
    """What the recorder stores for frame k: the observation at time t, the full-rate IMU
    samples that arrived since frame k-1, and the action commanded right after."""

    t: float
    obs: dict
    imu: Any  # ImuBatch
    action: np.ndarray  # (10,)
    ee_pos: np.ndarray
    ee_quat: np.ndarray
    gripper: float
    privileged: dict


@dataclass
class Outcome:
    success: bool
    frames: int
    duration_s: float
    max_contact_force: float  # N, object-board (privileged: the measurement, not the policy's input)
    events: list[dict] = field(default_factory=list)
    stage: str = ""


def make_env(render: bool = True, **overrides: Any):
    """The registered env without gymnasium's checker wrapper (it re-validates every step)."""
    import gymnasium as gym

    import trantac.sim  # noqa: F401  (registers the env)

    return gym.make("trantac/SlotInsertion-v0", disable_env_checker=True, render=render, **overrides)


def run_episode(env, agent: Agent, seed: int, object: str, delta_mm: float, direction: str,
                on_frame: Callable[[Frame], None] | None = None) -> Outcome:
    """Run until the env reports success or truncation, or the agent is done."""
    return run_with_options(env, agent, seed, slot_options(object, delta_mm, direction), on_frame)


def slot_options(object: str, delta_mm: float, direction: str) -> dict:
    """The slot env's reset options for one start (object, delta, direction), checked."""
    if direction not in DIRECTIONS:
        raise ValueError(f"direction must be one of {DIRECTIONS}, got {direction!r}")
    return {"object": object, "delta_mm": float(delta_mm), "direction": direction}


def run_with_options(env, agent: Agent, seed: int, options: dict | None = None,
                     on_frame: Callable[[Frame], None] | None = None) -> Outcome:
    """The episode loop for any of the simulated tasks: reset with `options`, then frames
    until the env reports success or truncation, or the agent is done."""
    obs, info = env.reset(seed=int(seed), options=options or None)
    u = env.unwrapped
    world = u.world
    agent.reset(seed, obs, info["privileged"], world.frame_dt, world.gripper_command())
    fmax = 0.0
    frames = 0
    t0 = float(info["time"])
    imu = u.last_imu
    action = None
    executed = getattr(agent, "executed", None)
    while True:
        priv = info["privileged"]
        fmax = max(fmax, float(priv["contact_force"]))
        finished = frames > 0 and (terminated or truncated or agent.done)
        # After the end, the last command is held: what a person does once done.
        action = action if finished else np.asarray(agent.act(obs, priv, float(info["time"])), np.float32)
        if on_frame is not None:
            pos, quat = world.ee_pose()
            on_frame(Frame(float(info["time"]), obs, imu, action, pos, quat, world.gripper_width(), priv))
        frames += 1
        if finished:
            break
        # a disturbed demonstrator (demonstrators/perturb.py) executes other than it records
        obs, _r, terminated, truncated, info = env.step(executed(action) if executed else action)
        imu = u.last_imu
    return Outcome(
        success=bool(info["is_success"]), frames=frames, duration_s=float(info["time"]) - t0,
        max_contact_force=fmax, events=list(agent.events), stage=getattr(agent, "stage", ""),
    )
